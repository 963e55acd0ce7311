#include "auth.hpp"

#include <openssl/crypto.h>
#include <openssl/sha.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace grancyl::server {
namespace fs = std::filesystem;
namespace {

std::array<unsigned char, 32> sha256(std::string_view s) {
  std::array<unsigned char, 32> d{};
  SHA256(reinterpret_cast<const unsigned char*>(s.data()), s.size(), d.data());
  return d;
}

std::string_view trim(std::string_view s) {
  const auto ws = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && ws(s.front())) s.remove_prefix(1);
  while (!s.empty() && ws(s.back())) s.remove_suffix(1);
  return s;
}

std::string read_pem(const fs::path& file, const char* what) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  if (!in || s.str().empty())
    throw std::runtime_error(std::string("cannot read ") + what + " " + file.string());
  return s.str();
}

constexpr int kLogBurst = 20;  // refusals logged per window
constexpr std::chrono::seconds kLogWindow{10};

}  // namespace

std::shared_ptr<TokenAuth> TokenAuth::from_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read --token-file " + file.string());
  struct stat st {};
  if (::stat(file.c_str(), &st) == 0 && (st.st_mode & (S_IRWXG | S_IRWXO)) != 0)
    spdlog::warn("token file {} is readable by group or others (chmod 600 it)", file.string());
  std::vector<std::string> tokens;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    for (char c : t)
      if (static_cast<unsigned char>(c) < 0x21 || static_cast<unsigned char>(c) > 0x7e)
        throw std::runtime_error("--token-file " + file.string() + ":" + std::to_string(lineno) +
                                 ": a token may only hold printable ASCII without spaces");
    tokens.emplace_back(t);
  }
  if (tokens.empty()) throw std::runtime_error("--token-file " + file.string() + " holds no token");
  return std::make_shared<TokenAuth>(tokens);
}

TokenAuth::TokenAuth(const std::vector<std::string>& tokens) {
  for (const std::string& t : tokens) digests_.push_back(sha256(t));
}

bool TokenAuth::checked_by_handler(std::string_view method) {
  if (method.starts_with("/grancyl.v1.Grancyl/")) return true;
#if GRANCYL_OWN_REFLECTION_V1
  // Ours (server/reflection_v1.cpp), not gRPC's: that one the interceptor checks.
  if (method == "/grpc.reflection.v1.ServerReflection/ServerReflectionInfo") return true;
#endif
  return false;
}

bool TokenAuth::exempt(std::string_view method) {
  return method.starts_with("/grpc.health.v1.Health/");
}

bool TokenAuth::known(std::string_view token) const {
  // Compare digests, all of them, without an early exit: the time taken says nothing about
  // how much of a token was right.
  const auto d = sha256(token);
  int match = 0;
  for (const auto& k : digests_) match |= CRYPTO_memcmp(d.data(), k.data(), d.size()) == 0;
  return match != 0;
}

std::optional<std::string> TokenAuth::check(const Metadata& md) const {
  auto [it, end] = md.equal_range("authorization");
  if (it == end) return "no bearer token (send the metadata `authorization: Bearer TOKEN`)";
  for (; it != end; ++it) {
    const std::string_view v(it->second.data(), it->second.size());
    constexpr std::string_view kScheme = "bearer ";
    if (v.size() <= kScheme.size()) continue;
    bool scheme_ok = true;
    for (std::size_t i = 0; i < kScheme.size(); ++i)
      scheme_ok &= static_cast<char>(std::tolower(static_cast<unsigned char>(v[i]))) == kScheme[i];
    if (scheme_ok && known(trim(v.substr(kScheme.size())))) return std::nullopt;
  }
  return "invalid bearer token";
}

void TokenAuth::log_refusal(std::string_view method, std::string_view peer,
                            std::string_view why) const {
  std::lock_guard lk(log_mu_);
  const auto now = std::chrono::steady_clock::now();
  if (now - window_start_ >= kLogWindow) {
    if (suppressed_ > 0)
      spdlog::warn("{} more unauthenticated calls were refused without a log line", suppressed_);
    window_start_ = now;
    logged_in_window_ = 0;
    suppressed_ = 0;
  }
  if (logged_in_window_ < kLogBurst) {
    ++logged_in_window_;
    spdlog::warn("unauthenticated call to {} from {}: {}", method, peer, why);
  } else {
    ++suppressed_;
  }
}

grpc::Status TokenAuth::authenticate(const grpc::ServerContext& ctx,
                                     std::string_view method) const {
  const auto why = check(ctx.client_metadata());
  if (!why) return grpc::Status::OK;
  log_refusal(method, ctx.peer(), *why);
  return {grpc::StatusCode::UNAUTHENTICATED, *why};
}

namespace {

class AuthInterceptor : public grpc::experimental::Interceptor {
 public:
  AuthInterceptor(grpc::experimental::ServerRpcInfo* info, std::shared_ptr<const TokenAuth> auth)
      : info_(info), auth_(std::move(auth)) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    using grpc::experimental::InterceptionHookPoints;
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::POST_RECV_INITIAL_METADATA)) {
      const std::string_view method = info_->method() ? info_->method() : "";
      // Our own handlers answer UNAUTHENTICATED themselves; health needs no token.
      if (!TokenAuth::checked_by_handler(method) && !TokenAuth::exempt(method)) {
        if (const auto* md = methods->GetRecvInitialMetadata()) {
          if (const auto why = auth_->check(*md)) {
            auth_->log_refusal(method, info_->server_context()->peer(), *why);
            info_->server_context()->TryCancel();
          }
        }
      }
    }
    methods->Proceed();
  }

 private:
  grpc::experimental::ServerRpcInfo* info_;
  std::shared_ptr<const TokenAuth> auth_;
};

}  // namespace

grpc::experimental::Interceptor* AuthInterceptorFactory::CreateServerInterceptor(
    grpc::experimental::ServerRpcInfo* info) {
  return new AuthInterceptor(info, auth_);
}

std::shared_ptr<grpc::ServerCredentials> server_credentials(const TlsFiles& f) {
  if (f.cert.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions opt(
      f.client_ca.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                          : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
  pair.cert_chain = read_pem(f.cert, "--tls-cert");
  pair.private_key = read_pem(f.key, "--tls-key");
  opt.pem_key_cert_pairs.push_back(std::move(pair));
  if (!f.client_ca.empty()) opt.pem_root_certs = read_pem(f.client_ca, "--tls-client-ca");
  return grpc::SslServerCredentials(opt);
}

std::string peer_address(std::string_view peer) {
  const auto colon = peer.rfind(':');
  if (colon == std::string_view::npos || colon + 1 >= peer.size()) return std::string(peer);
  for (char c : peer.substr(colon + 1))
    if (c < '0' || c > '9') return std::string(peer);
  const std::string_view host = peer.substr(0, colon);
  const bool v4 = host.starts_with("ipv4:") && host.size() > 5;
  const bool v6 = host.starts_with("ipv6:") && (host.ends_with("]") || host.ends_with("%5D"));
  return std::string(v4 || v6 ? host : peer);
}

}  // namespace grancyl::server
