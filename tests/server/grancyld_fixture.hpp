// Shared pieces of the hardening tests (security, limits, faults, load): tiny scenes and a
// fixture with a real grancyld and helpers over its stub.
#pragma once

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon_harness.hpp"
#include "grancyl/v1/grancyl.grpc.pb.h"

namespace grancyl::test {

namespace v1 = grancyl::v1;

// D = 10, L = 8, 200 particles: about a second a revolution on one core.
inline std::string tiny_scene(double revolutions, double checkpoint_interval = 0.1,
                              int snapshot_every = 0, const std::string& name = "tiny",
                              double sample_interval = 0.05) {
  std::ostringstream s;
  s << "name = \"" << name << "\"\n"
    << "dt = 0.005\nrevolutions = " << revolutions << "\nthreads = 1\n"
    << "[drum]\ndiameter = 10.0\nlength = 8.0\nomega = 0.5\n"
    << "[fill]\nn = 200\nseed = 7\n"
    << "[output]\nsample_interval = " << sample_interval
    << "\ncheckpoint_interval = " << checkpoint_interval
    << "\ncheckpoints_kept = 3\nsnapshot_every = " << snapshot_every << "\n";
  return s.str();
}

class DaemonFixture : public ::testing::Test {
 protected:
  std::filesystem::path data_dir() const { return tmp_.path() / "data"; }

  void start_daemon(std::vector<std::string> args = {"--max-concurrent-runs", "1",
                                                     "--threads-per-run", "1"},
                    std::shared_ptr<grpc::ChannelCredentials> creds = nullptr) {
    daemon_.reset();
    daemon_ = std::make_unique<Daemon>(data_dir(), args, creds);
    stub_ = v1::Grancyl::NewStub(daemon_->channel());
  }

  void TearDown() override {
    if (daemon_ && (HasFailure() || std::getenv("GRANCYLD_TEST_LOG")))
      std::cerr << "---- grancyld log ----\n" << daemon_->log();
  }

  grpc::Status try_submit(const std::string& id, const std::string& toml, bool start,
                          v1::SubmitRunResponse* resp = nullptr) {
    v1::SubmitRunRequest req;
    req.set_run_id(id);
    req.set_scene_toml(toml);
    req.set_start(start);
    v1::SubmitRunResponse local;
    auto ctx = context();
    return stub_->SubmitRun(ctx.get(), req, resp ? resp : &local);
  }

  v1::RunInfo submit(const std::string& id, const std::string& toml, bool start) {
    v1::SubmitRunResponse resp;
    const grpc::Status st = try_submit(id, toml, start, &resp);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return resp.run();
  }

  v1::RunInfo get(const std::string& id) {
    v1::GetRunRequest req;
    req.set_run_id(id);
    v1::RunInfo info;
    auto ctx = context();
    const grpc::Status st = stub_->GetRun(ctx.get(), req, &info);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return info;
  }

  v1::RunInfo wait_for(const std::string& id, std::set<v1::RunState> states, double seconds = 120) {
    const auto give_up = std::chrono::steady_clock::now() +
                         std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                             std::chrono::duration<double>(seconds));
    for (;;) {
      v1::RunInfo info = get(id);
      if (states.count(info.state())) return info;
      if (std::chrono::steady_clock::now() > give_up) {
        ADD_FAILURE() << "run " << id << " stuck in " << v1::RunState_Name(info.state());
        return info;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  void pause(const std::string& id) {
    v1::PauseRunRequest req;
    req.set_run_id(id);
    v1::RunInfo info;
    auto ctx = context();
    const grpc::Status st = stub_->PauseRun(ctx.get(), req, &info);
    EXPECT_TRUE(st.ok()) << st.error_message();
  }

  void resume(const std::string& id) {
    v1::ResumeRunRequest req;
    req.set_run_id(id);
    v1::RunInfo info;
    auto ctx = context();
    const grpc::Status st = stub_->ResumeRun(ctx.get(), req, &info);
    EXPECT_TRUE(st.ok()) << st.error_message();
  }

  // The status of a StreamSnapshots call that is expected to fail before its first frame.
  grpc::Status refused_stream(const v1::StreamSnapshotsRequest& req) {
    auto ctx = context(30);
    auto reader = stub_->StreamSnapshots(ctx.get(), req);
    v1::Frame f;
    EXPECT_FALSE(reader->Read(&f)) << "a frame came";
    return reader->Finish();
  }

  std::vector<v1::Event> events(const std::string& id) {
    v1::GetEventsRequest req;
    req.set_run_id(id);
    v1::GetEventsResponse resp;
    auto ctx = context();
    EXPECT_TRUE(stub_->GetEvents(ctx.get(), req, &resp).ok());
    return {resp.events().begin(), resp.events().end()};
  }

  std::vector<v1::Sample> samples(const std::string& id) {
    v1::GetSamplesRequest req;
    req.set_run_id(id);
    req.set_since_step(-1);
    v1::GetSamplesResponse resp;
    auto ctx = context();
    EXPECT_TRUE(stub_->GetSamples(ctx.get(), req, &resp).ok());
    return {resp.samples().begin(), resp.samples().end()};
  }

  TempDir tmp_;
  std::unique_ptr<Daemon> daemon_;
  std::unique_ptr<v1::Grancyl::Stub> stub_;
};

}  // namespace grancyl::test
