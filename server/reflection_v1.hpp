// grpc.reflection.v1.ServerReflection: the stable version of gRPC server reflection, which
// Debian 12's gRPC does not provide (its plugin serves grpc.reflection.v1alpha, kept beside
// this). Answers from the descriptors linked into the daemon (the generated pool), so every
// service it offers can be described and called by a client that has no .proto files.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "auth.hpp"
#include "grpc/reflection/v1/reflection.grpc.pb.h"

namespace grancyl::server {

class ReflectionV1Service final : public grpc::reflection::v1::ServerReflection::Service {
 public:
  // `services`: the fully qualified names list_services answers with. `auth`: null, or the
  // tokens a call must carry (refused with UNAUTHENTICATED, as grancyl.v1 calls are).
  ReflectionV1Service(std::vector<std::string> services, std::shared_ptr<const TokenAuth> auth);

  grpc::Status ServerReflectionInfo(
      grpc::ServerContext* ctx,
      grpc::ServerReaderWriter<grpc::reflection::v1::ServerReflectionResponse,
                               grpc::reflection::v1::ServerReflectionRequest>* stream) override;

  // The answer to one request (one response per request, in order, as the protocol says).
  grpc::reflection::v1::ServerReflectionResponse answer(
      const grpc::reflection::v1::ServerReflectionRequest& request) const;

 private:
  std::vector<std::string> services_;
  std::shared_ptr<const TokenAuth> auth_;
};

}  // namespace grancyl::server
