// From a failed gRPC call to an exit code and a one-line message that says what to do.
#pragma once

#include <grpcpp/support/status.h>

#include <string>
#include <string_view>

#include "exit_codes.hpp"

namespace grancyl::client {

// UNAVAILABLE is always "unreachable"; DEADLINE_EXCEEDED is when the channel never connected
// (`connected` false), a server error otherwise, like every other code.
ExitCode exit_code_for(grpc::StatusCode code, bool connected);

// "cannot reach grancyld at ADDRESS: is it running? start it with `grancyld --data-dir DIR`"
std::string unreachable_message(std::string_view address);

// `action` says what was being done ("pause run r1"); the result names the gRPC code, the
// server's message and, for some codes, a hint ("list runs with `grancyl-client list`").
std::string server_error_message(std::string_view action, const grpc::Status& status);

// ClientError for a failed status (not for an OK one).
ClientError error_for(const grpc::Status& status, std::string_view action, std::string_view address,
                      bool connected);

std::string status_code_name(grpc::StatusCode code);

}  // namespace grancyl::client
