#include "connection.hpp"

#include <chrono>
#include <fstream>
#include <sstream>

#include "exit_codes.hpp"
#include "status_mapping.hpp"

namespace grancyl::client {
namespace {

std::chrono::system_clock::time_point deadline_after(double seconds) {
  return std::chrono::system_clock::now() +
         std::chrono::duration_cast<std::chrono::system_clock::duration>(
             std::chrono::duration<double>(seconds));
}

std::string read_pem(const std::string& file, const char* option, const char* what) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream pem;
  pem << in.rdbuf();
  if (!in || pem.str().empty())
    throw ClientError(ExitCode::kUsage, std::string("cannot read ") + option + " " + file +
                                            ": give a PEM file with " + what);
  return pem.str();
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
  ssl.pem_root_certs = read_pem(o.tls_ca, "--tls-ca", "the server's CA certificate");
  if (!o.tls_cert.empty()) {
    ssl.pem_cert_chain = read_pem(o.tls_cert, "--tls-cert", "the client certificate");
    ssl.pem_private_key = read_pem(o.tls_key, "--tls-key", "the client certificate's private key");
  }
  return grpc::SslCredentials(ssl);
}

}  // namespace

Connection::Connection(const GlobalOptions& options) : options_(options) {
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
  if (!channel_->WaitForConnected(deadline_after(options_.timeout)))
    throw ClientError(ExitCode::kUnreachable, unreachable_message(options_.server));
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (!options_.token.empty()) ctx->AddMetadata("authorization", "Bearer " + options_.token);
  return ctx;
}

bool Connection::connected() const {
  return channel_->GetState(false) == GRPC_CHANNEL_READY;
}

void Connection::check(const grpc::Status& status, std::string_view action) const {
  if (status.ok()) return;
  throw error_for(status, action, options_.server, connected());
}

}  // namespace grancyl::client
