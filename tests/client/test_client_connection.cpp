// Connection against an in-process stand-in for grancyld: the bearer token travels as
// `authorization` metadata, --timeout bounds each call, and failures map to exit codes.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "closed_port.hpp"
#include "connection.hpp"
#include "exit_codes.hpp"

namespace gc = grancyl::client;
namespace v1 = grancyl::v1;

namespace {

// GetRun echoes the authorization header in RunInfo.name; run id "slow" sleeps first;
// "missing" is NOT_FOUND.
class FakeGrancyl final : public v1::Grancyl::Service {
  grpc::Status GetRun(grpc::ServerContext* ctx, const v1::GetRunRequest* req,
                      v1::RunInfo* info) override {
    if (req->run_id() == "missing") return {grpc::StatusCode::NOT_FOUND, "no run 'missing'"};
    if (req->run_id() == "slow") std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const auto& md = ctx->client_metadata();
    const auto it = md.find("authorization");
    info->set_run_id(req->run_id());
    if (it != md.end()) info->set_name(std::string(it->second.data(), it->second.size()));
    return grpc::Status::OK;
  }
};

class ClientConnection : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::ServerBuilder b;
    b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    b.RegisterService(&service_);
    server_ = b.BuildAndStart();
    ASSERT_TRUE(server_);
    options_.server = "127.0.0.1:" + std::to_string(port_);
  }
  void TearDown() override { server_->Shutdown(std::chrono::system_clock::now()); }

  v1::RunInfo get(gc::Connection& c, const std::string& id) {
    v1::GetRunRequest req;
    req.set_run_id(id);
    v1::RunInfo info;
    auto ctx = c.call_context();
    c.check(c.stub().GetRun(ctx.get(), req, &info), "get run " + id);
    return info;
  }

  FakeGrancyl service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  gc::GlobalOptions options_;
};

}  // namespace

TEST_F(ClientConnection, SendsTheBearerToken) {
  options_.token = "s3cret";
  gc::Connection c(options_);
  EXPECT_EQ(get(c, "r1").name(), "Bearer s3cret");
}

TEST_F(ClientConnection, NoTokenNoHeader) {
  gc::Connection c(options_);
  EXPECT_EQ(get(c, "r1").name(), "");
}

TEST_F(ClientConnection, ServerErrorsExit3) {
  gc::Connection c(options_);
  try {
    get(c, "missing");
    FAIL();
  } catch (const gc::ClientError& e) {
    EXPECT_EQ(e.code(), gc::ExitCode::kServer);
    EXPECT_NE(std::string(e.what()).find("NOT_FOUND: no run 'missing'"), std::string::npos);
  }
}

TEST_F(ClientConnection, DeadlineOnAConnectedServerIsAServerError) {
  options_.timeout = 0.3;
  gc::Connection c(options_);
  get(c, "r1");  // connects
  try {
    get(c, "slow");
    FAIL();
  } catch (const gc::ClientError& e) {
    EXPECT_EQ(e.code(), gc::ExitCode::kServer);
    EXPECT_NE(std::string(e.what()).find("--timeout"), std::string::npos) << e.what();
  }
}

// The refused address is a port held closed for the whole process, not the fixture's server
// shut down: a fresh channel to a just-stopped server can share gRPC's pooled subchannel while
// it still reads READY, and a freed port can go to a parallel test's server.
TEST_F(ClientConnection, StreamContextNeedsAServer) {
  gc::Connection live(options_);
  EXPECT_NO_THROW(live.stream_context());
  gc::GlobalOptions gone = options_;
  gone.server = grancyl::test::closed_port_address();
  gone.timeout = 0.5;
  gc::Connection dead(gone);
  try {
    dead.stream_context();
    FAIL();
  } catch (const gc::ClientError& e) {
    EXPECT_EQ(e.code(), gc::ExitCode::kUnreachable);
  }
}
