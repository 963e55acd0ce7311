#include "connection.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <fstream>
#include <sstream>

#include "exit_codes.hpp"
#include "grpc/health/v1/health.grpc.pb.h"
#include "status_mapping.hpp"

namespace grancyl::client {
namespace {

std::chrono::system_clock::time_point deadline_after(double seconds) {
  return std::chrono::system_clock::now() +
         std::chrono::duration_cast<std::chrono::system_clock::duration>(
             std::chrono::duration<double>(seconds));
}

// The file's text; a usage error if it cannot be read or lacks `marker`: gRPC would only log
// that it cannot load it and then fail every connection as if no server were there.
std::string read_pem(const std::string& file, const char* option, const char* what,
                     std::string_view marker) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream pem;
  pem << in.rdbuf();
  if (!in || pem.str().empty())
    throw ClientError(ExitCode::kUsage, std::string("cannot read ") + option + " " + file +
                                            ": give a PEM file with " + what);
  if (pem.str().find(marker) == std::string::npos)
    throw ClientError(ExitCode::kUsage, std::string(option) + " " + file +
                                            ": not a PEM file (no \"" + std::string(marker) +
                                            "\" line): give a PEM file with " + what);
  return pem.str();
}

constexpr std::string_view kCertificate = "-----BEGIN CERTIFICATE-----";
constexpr std::string_view kPrivateKey = "PRIVATE KEY-----";  // PKCS#8, RSA or EC

bool is_port(std::string_view port) {
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](unsigned char c) { return std::isdigit(c); }))
    return false;
  const int p = std::stoi(std::string(port));
  return p >= 1 && p <= 65535;
}

std::shared_ptr<grpc::ChannelCredentials> credentials_for(const GlobalOptions& o) {
  if (o.tls_cert.empty() != o.tls_key.empty())
    throw ClientError(ExitCode::kUsage,
                      "--tls-cert and --tls-key go together (a client certificate and its key)");
  if (o.tls_ca.empty()) {
    if (!o.tls_cert.empty())
      throw ClientError(ExitCode::kUsage,
                        "--tls-cert needs --tls-ca (client certificates are sent over TLS)");
    return grpc::InsecureChannelCredentials();
  }
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = read_pem(o.tls_ca, "--tls-ca", "the server's CA certificate", kCertificate);
  if (!o.tls_cert.empty()) {
    ssl.pem_cert_chain = read_pem(o.tls_cert, "--tls-cert", "the client certificate", kCertificate);
    ssl.pem_private_key =
        read_pem(o.tls_key, "--tls-key", "the client certificate's private key", kPrivateKey);
  }
  return grpc::SslCredentials(ssl);
}

}  // namespace

std::optional<std::string> server_address_problem(std::string_view a) {
  // gRPC's own target forms pass as they are.
  for (std::string_view scheme : {"dns:", "unix:", "unix-abstract:", "ipv4:", "ipv6:", "vsock:"})
    if (a.starts_with(scheme)) return std::nullopt;
  constexpr const char* kForm = "give HOST:PORT, e.g. 127.0.0.1:50051 ([::1]:50051 for IPv6)";
  std::string_view host, port;
  if (a.starts_with('[')) {
    const std::size_t close = a.find(']');
    if (close == std::string_view::npos || a.substr(close + 1, 1) != ":")
      return std::string("not an address: ") + kForm;
    host = a.substr(1, close - 1);
    port = a.substr(close + 2);
  } else {
    const std::size_t colon = a.rfind(':');
    if (colon == std::string_view::npos) return std::string("no port: ") + kForm;
    host = a.substr(0, colon);
    port = a.substr(colon + 1);
    if (host.find(':') != std::string_view::npos)
      return std::string("an IPv6 address goes in brackets: ") + kForm;
  }
  const bool name_chars = std::all_of(host.begin(), host.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == ':' || c == '%';
  });
  if (host.empty() || !name_chars) return std::string("not a host name or IP address: ") + kForm;
  if (!is_port(port)) return "the port must be a number in [1, 65535]: " + std::string(kForm);
  return std::nullopt;
}

Connection::Connection(const GlobalOptions& options) : options_(options) {
  if (auto problem = server_address_problem(options_.server))
    throw ClientError(ExitCode::kUsage, "--server " + options_.server + ": " + *problem);
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 * 1024 * 1024);  // big sample pages and frames
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 0);           // fail fast when nobody listens
  if (!options_.tls_server_name.empty()) args.SetSslTargetNameOverride(options_.tls_server_name);
  channel_ = grpc::CreateCustomChannel(options_.server, credentials_for(options_), args);
  stub_ = grancyl::v1::Grancyl::NewStub(channel_);
}

std::unique_ptr<grpc::ClientContext> Connection::bounded_stream_context() const {
  return call_context();
}

std::unique_ptr<grpc::ClientContext> Connection::call_context() const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(deadline_after(options_.timeout));
  if (!options_.token.empty()) ctx->AddMetadata("authorization", "Bearer " + options_.token);
  return ctx;
}

std::unique_ptr<grpc::ClientContext> Connection::stream_context() {
  if (!channel_->WaitForConnected(deadline_after(options_.timeout))) {
    // The wait gives no reason; a call on the failed channel fails at once with gRPC's (a
    // name that does not resolve, a TLS mismatch). Health needs no token.
    std::string why;
    if (channel_->GetState(false) == GRPC_CHANNEL_TRANSIENT_FAILURE) {
      grpc::ClientContext probe;
      probe.set_deadline(deadline_after(std::min(1.0, options_.timeout)));
      grpc::health::v1::HealthCheckResponse resp;
      const grpc::Status st = grpc::health::v1::Health::NewStub(channel_)->Check(
          &probe, grpc::health::v1::HealthCheckRequest(), &resp);
      why = st.error_message();
    }
    if (!connected())
      throw ClientError(ExitCode::kUnreachable,
                        unreachable_message(options_.server, why, transport()));
  }
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (!options_.token.empty()) ctx->AddMetadata("authorization", "Bearer " + options_.token);
  return ctx;
}

bool Connection::connected() const {
  return channel_->GetState(false) == GRPC_CHANNEL_READY;
}

void Connection::check(const grpc::Status& status, std::string_view action) const {
  if (status.ok()) return;
  throw error_for(status, action, options_.server, connected(), transport());
}

}  // namespace grancyl::client
