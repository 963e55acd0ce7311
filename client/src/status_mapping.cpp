#include "status_mapping.hpp"

#include <algorithm>
#include <cctype>

namespace grancyl::client {

ExitCode exit_code_for(grpc::StatusCode code, bool connected) {
  if (code == grpc::StatusCode::UNAVAILABLE) return ExitCode::kUnreachable;
  if (code == grpc::StatusCode::DEADLINE_EXCEEDED && !connected) return ExitCode::kUnreachable;
  return ExitCode::kServer;
}

std::string unreachable_message(std::string_view address, std::string_view details,
                                Transport transport) {
  std::string text(details);
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const auto says = [&](std::string_view what) { return text.find(what) != std::string::npos; };
  const std::string at = "cannot reach grancyld at " + std::string(address);
  // gRPC's resolver: "DNS resolution failed for ADDRESS: unparseable host:port", or the
  // resolver's own reason (no such name, no DNS server).
  if (says("dns resolution failed"))
    return says("unparseable")
               ? at + ": not a HOST:PORT address; check --server (e.g. 127.0.0.1:50051)"
               : at + ": the host name does not resolve; check --server";
  if (transport.tls) {
    // The handshake's OpenSSL reason, as gRPC passes it on.
    if (says("wrong version number"))
      return at +
             " over TLS: the server may not use TLS (leave out --tls-ca for a plaintext "
             "grancyld)";
    if (says("certificate verify failed"))
      return at + ": its TLS certificate is not signed by the CA in --tls-ca; check --tls-ca";
    if (says("peer name"))
      return at +
             ": its TLS certificate is not for this host name; check --tls-server-name "
             "(or the --server host)";
    if (says("ssl") || says("handshake") || says("tls"))
      return at + ": the TLS handshake failed; check --tls-ca" +
             (transport.client_cert ? ", --tls-cert and --tls-key"
                                    : " and whether the server requires a client certificate "
                                      "(--tls-cert, --tls-key)");
  }
  // A server that closes the connection before HTTP/2 starts: a TLS server met in plaintext,
  // or a mutual-TLS server met without a client certificate.
  if (says("socket closed") || says("connection reset")) {
    if (!transport.tls)
      return at + ": the server closed the connection; it may require TLS: check --tls-ca";
    if (!transport.client_cert)
      return at +
             ": the server closed the TLS connection; it may require a client "
             "certificate: check --tls-cert and --tls-key";
  }
  return at + ": is it running? start it with `grancyld --data-dir DIR`";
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
                      bool connected, Transport transport) {
  const ExitCode code = exit_code_for(status.error_code(), connected);
  if (code == ExitCode::kUnreachable) {
    // A server that answered UNAVAILABLE itself (shutting down) says so; say it on.
    if (connected && !status.error_message().empty())
      return {code, "grancyld at " + std::string(address) +
                        " is unavailable: " + status.error_message() + "; try again later"};
    return {code, unreachable_message(address, status.error_message(), transport)};
  }
  return {code, server_error_message(action, status)};
}

}  // namespace grancyl::client
