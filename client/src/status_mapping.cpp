#include "status_mapping.hpp"

namespace grancyl::client {

ExitCode exit_code_for(grpc::StatusCode code, bool connected) {
  if (code == grpc::StatusCode::UNAVAILABLE) return ExitCode::kUnreachable;
  if (code == grpc::StatusCode::DEADLINE_EXCEEDED && !connected) return ExitCode::kUnreachable;
  return ExitCode::kServer;
}

std::string unreachable_message(std::string_view address) {
  return "cannot reach grancyld at " + std::string(address) +
         ": is it running? start it with `grancyld --data-dir DIR`";
}

std::string status_code_name(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "code " + std::to_string(static_cast<int>(code));
  }
}

namespace {

// What to do next, where the code (and for some codes the server's message) tells.
std::string_view hint_for(const grpc::Status& status) {
  const std::string& message = status.error_message();
  const auto says = [&](std::string_view text) { return message.find(text) != std::string::npos; };
  switch (status.error_code()) {
    case grpc::StatusCode::NOT_FOUND:
      // Only a missing run has a listing to look in (not an artifact, nor a health service).
      return message.starts_with("no run ") ? "list runs with `grancyl-client list`" : "";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "pass the server's token with --token TOKEN";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "this token may not do that";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "see the run's state with `grancyl-client status ID`";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      // A full queue or too many streams pass; a size limit of the server stays. Too many
      // unfinished runs: the server's message says what to do.
      if (says("queue is full") || says("too many open streams"))
        return "the server is busy; try again later";
      if (says("not finished yet")) return "";
      return says("at most") || says("limit") ? "a limit set by the server's operator: retrying "
                                                "will not help"
                                              : "";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "allow more time with --timeout SECONDS";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "the server is older than this client";
    default:
      return {};
  }
}

}  // namespace

std::string server_error_message(std::string_view action, const grpc::Status& status) {
  std::string m = std::string(action) + ": " + status_code_name(status.error_code());
  if (!status.error_message().empty()) m += ": " + status.error_message();
  const auto hint = hint_for(status);
  if (!hint.empty()) m += " (" + std::string(hint) + ")";
  return m;
}

ClientError error_for(const grpc::Status& status, std::string_view action, std::string_view address,
                      bool connected) {
  const ExitCode code = exit_code_for(status.error_code(), connected);
  if (code == ExitCode::kUnreachable) {
    // A server that answered UNAVAILABLE itself (shutting down) says so; say it on.
    if (connected && !status.error_message().empty())
      return {code, "grancyld at " + std::string(address) +
                        " is unavailable: " + status.error_message() + "; try again later"};
    return {code, unreachable_message(address)};
  }
  return {code, server_error_message(action, status)};
}

}  // namespace grancyl::client
