// grancyl-client's exit statuses, and the error that carries one up to main().
#pragma once

#include <stdexcept>
#include <string>

namespace grancyl::client {

enum class ExitCode : int {
  kOk = 0,
  kUsage = 2,        // bad command line or unreadable input file
  kServer = 3,       // the server answered with an error (or the run failed)
  kUnreachable = 4,  // no server at the address (UNAVAILABLE, or no connection in time)
};

// Thrown by commands; main() prints what() as one line and exits with code().
class ClientError : public std::runtime_error {
 public:
  ClientError(ExitCode code, const std::string& message)
      : std::runtime_error(message), code_(code) {}
  ExitCode code() const noexcept { return code_; }

 private:
  ExitCode code_;
};

}  // namespace grancyl::client
