// Domain errors of grancyld. The run manager throws these; the gRPC layer maps each code to a
// grpc::StatusCode (grpc_service.cpp) and nothing else knows about gRPC.
#pragma once

#include <stdexcept>
#include <string>

namespace grancyl::server {

enum class ErrorCode {
  kNotFound,            // no such run / artifact
  kInvalidArgument,     // malformed request, invalid scene (message names the field)
  kAlreadyExists,       // run id taken
  kFailedPrecondition,  // illegal state transition, artifact changed under a resume
  kResourceExhausted,   // queue full, too many streams, scene too large
  kOutOfRange,          // artifact offset past the end of the file
  kUnavailable,         // the daemon is shutting down
  kDeadlineExceeded,    // a wait=true request was accepted but did not complete in time
  kAborted,             // an artifact changed while it was being sent: retry from the start
  kInternal,            // I/O or database failure
};

class ServiceError : public std::runtime_error {
 public:
  ServiceError(ErrorCode code, const std::string& message)
      : std::runtime_error(message), code_(code) {}
  ErrorCode code() const noexcept { return code_; }

 private:
  ErrorCode code_;
};

}  // namespace grancyl::server
