// Access control of grancyld: bearer tokens (--token-file) and the TLS server credentials
// (--tls-cert / --tls-key / --tls-client-ca).
//
// Every call must carry `authorization: Bearer <token>` with one of the tokens of the token
// file, except the grpc.health.v1.Health methods (probes and container HEALTHCHECKs have no
// token). Our own handlers (grancyl.v1.Grancyl, grpc.reflection.v1) check it themselves and
// answer UNAUTHENTICATED; every other service (gRPC's grpc.reflection.v1alpha) is checked by an
// interceptor, which can only cancel the call (gRPC C++ interceptors cannot choose the status).
// Refusals are logged with the peer address and the reason, never with the token.
#pragma once

#include <grpcpp/grpcpp.h>
#include <grpcpp/support/server_interceptor.h>

#include <array>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace grancyl::server {

class TokenAuth {
 public:
  // Tokens, one per line; blank lines and lines starting with '#' are skipped, surrounding
  // white space is dropped. Throws std::runtime_error if the file cannot be read or holds no
  // token (the message never contains a token).
  static std::shared_ptr<TokenAuth> from_file(const std::filesystem::path& file);
  explicit TokenAuth(const std::vector<std::string>& tokens);

  std::size_t size() const { return digests_.size(); }

  // True for the methods whose handlers call authenticate() themselves.
  static bool checked_by_handler(std::string_view method);

  // True for methods that need no token ("/grpc.health.v1.Health/Check", ".../Watch").
  static bool exempt(std::string_view method);

  // Why the call's metadata does not authenticate it; nullopt if it does.
  using Metadata = std::multimap<grpc::string_ref, grpc::string_ref>;
  std::optional<std::string> check(const Metadata& md) const;

  // check() for a grancyl.v1 handler: OK, or UNAUTHENTICATED (logged, rate-limited).
  grpc::Status authenticate(const grpc::ServerContext& ctx, std::string_view method) const;

  // Logs one refused call: "unauthenticated call to METHOD from PEER: WHY" (rate-limited).
  void log_refusal(std::string_view method, std::string_view peer, std::string_view why) const;

 private:
  bool known(std::string_view token) const;             // constant time in the token's content
  std::vector<std::array<unsigned char, 32>> digests_;  // SHA-256 of each token

  mutable std::mutex log_mu_;
  mutable std::chrono::steady_clock::time_point window_start_{};
  mutable int logged_in_window_ = 0;
  mutable long suppressed_ = 0;
};

// Checks calls to the services whose handlers do not (checked_by_handler) and that need a token.
class AuthInterceptorFactory : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit AuthInterceptorFactory(std::shared_ptr<const TokenAuth> auth) : auth_(std::move(auth)) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override;

 private:
  std::shared_ptr<const TokenAuth> auth_;
};

// TLS or plaintext server credentials from the config's paths. Throws std::runtime_error
// naming a file that cannot be read.
struct TlsFiles {
  std::filesystem::path cert, key, client_ca;
};
std::shared_ptr<grpc::ServerCredentials> server_credentials(const TlsFiles& files);

// "ipv4:127.0.0.1:5555" -> "ipv4:127.0.0.1", "ipv6:[::1]:5555" -> "ipv6:[::1]": the client's
// address without its port (streams are limited per address).
std::string peer_address(std::string_view peer);

}  // namespace grancyl::server
