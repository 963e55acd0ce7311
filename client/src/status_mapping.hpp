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

// How the client dialled: what a failed connection's reason is read against.
struct Transport {
  bool tls = false;          // --tls-ca given
  bool client_cert = false;  // --tls-cert given
};

// "cannot reach grancyld at ADDRESS: " and why, from gRPC's `details` (the UNAVAILABLE
// status message): a host name that does not resolve, an address gRPC cannot parse, a TLS
// mismatch or a failed certificate check; otherwise "is it running? start it with
// `grancyld --data-dir DIR`".
std::string unreachable_message(std::string_view address, std::string_view details = {},
                                Transport transport = {});

// `action` says what was being done ("pause run r1"); the result names the gRPC code, the
// server's message and, for some codes, a hint ("list runs with `grancyl-client list`").
std::string server_error_message(std::string_view action, const grpc::Status& status);

// ClientError for a failed status (not for an OK one).
ClientError error_for(const grpc::Status& status, std::string_view action, std::string_view address,
                      bool connected, Transport transport = {});

std::string status_code_name(grpc::StatusCode code);

}  // namespace grancyl::client
