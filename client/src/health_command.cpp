// health: grpc.health.v1.Health/Check, for container HEALTHCHECKs and scripts. Needs no token.
#include <cstdio>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "grpc/health/v1/health.grpc.pb.h"
#include "json_text.hpp"

namespace grancyl::client {

int health_command(Connection& c, const std::string& service) {
  using grpc::health::v1::HealthCheckResponse;
  auto stub = grpc::health::v1::Health::NewStub(c.channel());
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service);
  HealthCheckResponse resp;
  auto ctx = c.call_context();
  const std::string what = service.empty() ? "grancyld" : service;
  c.check(stub->Check(ctx.get(), req, &resp), "health of " + what);
  const std::string status = HealthCheckResponse::ServingStatus_Name(resp.status());
  if (c.options().json)
    std::printf("{\"service\":%s,\"status\":%s}\n", json_string(service).c_str(),
                json_string(status).c_str());
  else
    std::printf("%s\n", status.c_str());
  if (resp.status() == HealthCheckResponse::SERVING) return 0;
  std::fprintf(stderr, "grancyl-client: %s at %s is %s\n", what.c_str(), c.options().server.c_str(),
               status.c_str());
  return static_cast<int>(ExitCode::kServer);
}

}  // namespace grancyl::client
