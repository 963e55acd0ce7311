// The channel to grancyld, with the global options applied to every call: bearer token,
// TLS roots and deadline.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "global_options.hpp"
#include "grancyl/v1/grancyl.grpc.pb.h"
#include "status_mapping.hpp"

namespace grancyl::client {

// Why `address` is no --server address, or nullopt: HOST:PORT with a port in [1, 65535]
// ([ADDR]:PORT for IPv6), or a gRPC target with a scheme (unix:PATH, dns:///HOST:PORT, ...),
// which gRPC judges itself.
std::optional<std::string> server_address_problem(std::string_view address);

class Connection {
 public:
  // Throws ClientError(kUsage) if --server is not an address, a TLS file cannot be read or
  // holds no PEM certificate (key), or --tls-cert / --tls-key come without --tls-ca or
  // without each other.
  explicit Connection(const GlobalOptions& options);

  grancyl::v1::Grancyl::Stub& stub() { return *stub_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  const GlobalOptions& options() const { return options_; }

  // For a unary call: deadline --timeout from now, plus the token.
  std::unique_ptr<grpc::ClientContext> call_context() const;
  // For a stream that may last as long as the run: no deadline, plus the token. Waits up to
  // --timeout for the connection first and throws ClientError(kUnreachable) without one.
  std::unique_ptr<grpc::ClientContext> stream_context();
  // A stream bounded by --timeout as a whole.
  std::unique_ptr<grpc::ClientContext> bounded_stream_context() const;

  // Nothing for OK; otherwise throws the ClientError for `status` (see status_mapping.hpp).
  void check(const grpc::Status& status, std::string_view action) const;

  bool connected() const;

 private:
  Transport transport() const { return {!options_.tls_ca.empty(), !options_.tls_cert.empty()}; }

  GlobalOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<grancyl::v1::Grancyl::Stub> stub_;
};

}  // namespace grancyl::client
