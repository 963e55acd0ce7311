// Server limits of a real grancyld: every breach is a clear RESOURCE_EXHAUSTED or
// INVALID_ARGUMENT that names the limit (its flag), and nothing is created by a refused call.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "grancyld_fixture.hpp"

namespace {

namespace v1 = grancyl::v1;
using grancyl::test::context;
using grancyl::test::DaemonFixture;
using grancyl::test::tiny_scene;

bool mentions(const grpc::Status& st, const std::string& what) {
  return st.error_message().find(what) != std::string::npos;
}

class LimitsTest : public DaemonFixture {};

TEST_F(LimitsTest, RunSizeAndLength) {
  // tiny_scene: 200 particles, omega 0.5, dt 0.005 -> 1257 steps per 0.5 revolution.
  start_daemon({"--max-particles", "1000", "--max-particle-steps", "300000",
                "--max-concurrent-runs", "1", "--threads-per-run", "1"});
  EXPECT_TRUE(try_submit("short", tiny_scene(0.5), false).ok());
  grpc::Status st = try_submit("long", tiny_scene(1.0), false);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(mentions(st, "--max-particle-steps")) << st.error_message();
  EXPECT_TRUE(mentions(st, "200 particles x 2514 steps")) << st.error_message();
  {  // validate_only says so too, before anything is stored.
    v1::SubmitRunRequest req;
    req.set_scene_toml(tiny_scene(1.0));
    req.set_validate_only(true);
    v1::SubmitRunResponse resp;
    auto ctx = context();
    st = stub_->SubmitRun(ctx.get(), req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_TRUE(mentions(st, "--max-particle-steps")) << st.error_message();
  }
  {  // Too many particles.
    v1::SubmitRunRequest req;
    req.set_scene_toml(tiny_scene(0.01));
    req.mutable_scene()->mutable_fill()->set_n(5000);
    req.mutable_scene()->mutable_drum()->set_diameter(30);
    req.mutable_scene()->mutable_drum()->set_length(30);
    v1::SubmitRunResponse resp;
    auto ctx = context();
    st = stub_->SubmitRun(ctx.get(), req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_TRUE(mentions(st, "--max-particles")) << st.error_message();
  }
  // Steering: a slower drum makes the remaining run longer; past the limit it is refused.
  v1::RunInfo info;
  for (double omega : {0.2, -0.1}) {
    v1::SetOmegaRequest req;
    req.set_run_id("short");
    req.set_omega(omega);
    auto ctx = context();
    st = stub_->SetOmega(ctx.get(), req, &info);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << omega;
    EXPECT_TRUE(mentions(st, "--max-particle-steps")) << st.error_message();
  }
  {  // A drum at rest would never end: refused whatever the limits, as in a scene file.
    v1::SetOmegaRequest req;
    req.set_run_id("short");
    req.set_omega(0.0);
    auto ctx = context();
    st = stub_->SetOmega(ctx.get(), req, &info);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_TRUE(mentions(st, "must be non-zero")) << st.error_message();
  }
  {
    v1::SetOmegaRequest req;
    req.set_run_id("short");
    req.set_omega(-0.6);  // faster (either way round) is fine
    auto ctx = context();
    EXPECT_TRUE(stub_->SetOmega(ctx.get(), req, &info).ok());
  }
  v1::ListRunsRequest lr;
  v1::ListRunsResponse lresp;
  auto ctx = context();
  ASSERT_TRUE(stub_->ListRuns(ctx.get(), lr, &lresp).ok());
  EXPECT_EQ(lresp.runs_size(), 1);
}

TEST_F(LimitsTest, ConcurrentQueuedAndActiveRuns) {
  start_daemon({"--max-concurrent-runs", "1", "--threads-per-run", "1", "--max-queued-runs", "1",
                "--max-active-runs", "3"});
  submit("a", tiny_scene(30.0), true);  // holds the only worker
  wait_for("a", {v1::RUN_STATE_RUNNING});
  EXPECT_EQ(submit("b", tiny_scene(0.1), true).state(),
            v1::RUN_STATE_QUEUED);  // one runs at a time
  EXPECT_EQ(get("a").state(), v1::RUN_STATE_RUNNING);
  grpc::Status st = try_submit("c", tiny_scene(0.1), true);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(mentions(st, "--max-queued-runs")) << st.error_message();
  EXPECT_TRUE(try_submit("c", tiny_scene(0.1), false).ok());  // stored, not queued
  v1::RunInfo info;
  {
    v1::StartRunRequest req;
    req.set_run_id("c");
    auto ctx = context();
    st = stub_->StartRun(ctx.get(), req, &info);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_TRUE(mentions(st, "--max-queued-runs")) << st.error_message();
  }
  // Three unfinished runs (a running, b queued, c submitted): a fourth is refused.
  st = try_submit("d", tiny_scene(0.1), false);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(mentions(st, "--max-active-runs")) << st.error_message();
  {
    v1::CancelRunRequest req;
    req.set_run_id("c");
    auto ctx = context(30);
    ASSERT_TRUE(stub_->CancelRun(ctx.get(), req, &info).ok());
  }
  EXPECT_TRUE(try_submit("d", tiny_scene(0.1), false).ok());
  v1::CancelRunRequest req;
  req.set_run_id("a");
  auto ctx = context(30);
  ASSERT_TRUE(stub_->CancelRun(ctx.get(), req, &info).ok());
  EXPECT_EQ(wait_for("b", {v1::RUN_STATE_FINISHED}).state(), v1::RUN_STATE_FINISHED);
}

grpc::Status set_omega(v1::Grancyl::Stub& stub, const std::string& id, double omega,
                       v1::RunInfo* info = nullptr) {
  v1::SetOmegaRequest req;
  req.set_run_id(id);
  req.set_omega(omega);
  v1::RunInfo local;
  auto ctx = context();
  return stub.SetOmega(ctx.get(), req, info ? info : &local);
}

grpc::Status cancel(v1::Grancyl::Stub& stub, const std::string& id) {
  v1::CancelRunRequest req;
  req.set_run_id(id);
  v1::RunInfo info;
  auto ctx = context(30);
  return stub.CancelRun(ctx.get(), req, &info);
}

// 0 is no limit, as for the other limits (it refused every start: "0 runs waiting").
TEST_F(LimitsTest, ZeroMaxQueuedRunsIsNoLimit) {
  start_daemon({"--max-concurrent-runs", "1", "--threads-per-run", "1", "--max-queued-runs", "0"});
  submit("a", tiny_scene(30.0), true);  // holds the only worker
  wait_for("a", {v1::RUN_STATE_RUNNING});
  for (const char* id : {"b", "c", "d"})
    EXPECT_EQ(submit(id, tiny_scene(0.1), true).state(), v1::RUN_STATE_QUEUED) << id;
  EXPECT_TRUE(try_submit("e", tiny_scene(0.1), false).ok());
  {
    v1::StartRunRequest req;
    req.set_run_id("e");
    v1::RunInfo info;
    auto ctx = context();
    const grpc::Status st = stub_->StartRun(ctx.get(), req, &info);
    EXPECT_TRUE(st.ok()) << st.error_message();
    EXPECT_EQ(info.state(), v1::RUN_STATE_QUEUED);
  }
  for (const char* id : {"e", "d", "c", "b", "a"}) EXPECT_TRUE(cancel(*stub_, id).ok()) << id;
}

// A steered Omega is checked as a submitted scene's drum.omega: one so slow that the steps
// left overflow is refused naming omega and its range (1e-300 was accepted, and GetRun then
// showed a negative ETA); the warnings a new Omega brings go to the event log.
TEST_F(LimitsTest, SteerIsCheckedAsASubmittedOmega) {
  start_daemon();
  submit("s", tiny_scene(0.5), false);  // Froude 0.25: warned at submission already
  grpc::Status st = set_omega(*stub_, "s", 1e-300);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // 0.5 revolutions at dt 0.005 in fewer than 4e18 steps: |omega| > 1.5708e-16.
  EXPECT_EQ(st.error_message(),
            "omega = 1e-300: allowed range |omega| >= 1.58e-16 (the 0.5 revolutions still to go "
            "must take fewer than 4e18 steps at dt 0.005)");
  EXPECT_EQ(get("s").omega(), 0.5);
  EXPECT_EQ(set_omega(*stub_, "s", -1.57e-16).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(set_omega(*stub_, "s", -1.58e-16).ok());  // the bound printed passes

  const auto warnings_after = [&](std::int64_t seq) {
    std::vector<std::string> out;
    for (const auto& e : events("s"))
      if (e.seq() > seq && e.kind() == v1::EVENT_KIND_WARNING) out.push_back(e.message());
    return out;
  };
  v1::RunInfo info;
  std::int64_t seq = get("s").last_event_seq();
  ASSERT_TRUE(set_omega(*stub_, "s", 100, &info).ok());  // Froude 10^4: centrifuging
  std::vector<std::string> w = warnings_after(seq);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].rfind("drum.omega: Froude number 10000.000 > 0.2", 0), 0u) << w[0];
  seq = info.last_event_seq();
  ASSERT_TRUE(set_omega(*stub_, "s", 0.1).ok());  // Froude 0.01: nothing to warn of
  EXPECT_TRUE(warnings_after(seq).empty());
  EXPECT_TRUE(cancel(*stub_, "s").ok());
}

// A drum steered almost to rest finishes in no useful time: its ETA is unknown (-1), not a
// number past what a client's integer seconds hold.
TEST_F(LimitsTest, EtaOfANearlyStoppedDrumIsUnknown) {
  start_daemon();
  submit("slow", tiny_scene(50.0), true);
  wait_for("slow", {v1::RUN_STATE_RUNNING});
  for (int i = 0; i < 1000 && get("slow").samples() < 2; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  // 1.3e14 steps a revolution, 50 to go: millennia at any throughput.
  ASSERT_TRUE(set_omega(*stub_, "slow", 1e-11).ok());
  v1::RunInfo info = get("slow");
  for (int i = 0; i < 500 && !(info.omega() == 1e-11 && info.particle_steps_per_second() > 0);
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    info = get("slow");
  }
  ASSERT_GT(info.particle_steps_per_second(), 0);
  EXPECT_EQ(info.state(), v1::RUN_STATE_RUNNING);
  EXPECT_EQ(info.eta_seconds(), -1);
  EXPECT_TRUE(cancel(*stub_, "slow").ok());
}

// Opens WatchEvents streams on a run that never ends; each is open on the server once its
// first event (the backlog) has arrived.
struct OpenStream {
  std::unique_ptr<grpc::ClientContext> ctx;
  std::unique_ptr<grpc::ClientReader<v1::Event>> reader;
  grpc::Status close() {
    ctx->TryCancel();
    return reader->Finish();
  }
};

OpenStream open_watch(v1::Grancyl::Stub& stub, const std::string& id, bool* opened) {
  OpenStream s;
  s.ctx = context(60);
  v1::WatchEventsRequest req;
  req.set_run_id(id);
  s.reader = stub.WatchEvents(s.ctx.get(), req);
  v1::Event e;
  *opened = s.reader->Read(&e);
  return s;
}

TEST_F(LimitsTest, StreamsInAllAndPerClient) {
  start_daemon({"--max-streams", "3", "--max-streams-per-client", "0"});
  submit("idle", tiny_scene(0.1), false);
  std::vector<OpenStream> open;
  for (int i = 0; i < 3; ++i) {
    bool ok = false;
    open.push_back(open_watch(*stub_, "idle", &ok));
    ASSERT_TRUE(ok) << i;
  }
  bool ok = true;
  OpenStream extra = open_watch(*stub_, "idle", &ok);
  EXPECT_FALSE(ok);
  const grpc::Status st = extra.reader->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(mentions(st, "--max-streams)")) << st.error_message();
  open.back().close();
  open.pop_back();
  // The slot is given back when a stream ends.
  for (int tries = 0; tries < 50; ++tries) {
    OpenStream again = open_watch(*stub_, "idle", &ok);
    if (ok) {
      again.close();
      break;
    }
    again.reader->Finish();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(ok);
  for (auto& s : open) s.close();
}

TEST_F(LimitsTest, StreamsPerClient) {
  start_daemon({"--max-streams", "10", "--max-streams-per-client", "2"});
  submit("idle", tiny_scene(0.1), false);
  // Separate channels from the same address count together.
  auto other = v1::Grancyl::NewStub(
      grpc::CreateChannel(daemon_->address(), grpc::InsecureChannelCredentials()));
  bool ok1 = false, ok2 = false, ok3 = true;
  OpenStream a = open_watch(*stub_, "idle", &ok1);
  OpenStream b = open_watch(*other, "idle", &ok2);
  ASSERT_TRUE(ok1 && ok2);
  OpenStream c = open_watch(*stub_, "idle", &ok3);
  EXPECT_FALSE(ok3);
  const grpc::Status st = c.reader->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(mentions(st, "--max-streams-per-client")) << st.error_message();
  EXPECT_TRUE(mentions(st, "ipv4:127.0.0.1")) << st.error_message();
  // Unary calls are not streams.
  EXPECT_EQ(get("idle").state(), v1::RUN_STATE_SUBMITTED);
  a.close();
  b.close();
}

TEST_F(LimitsTest, MessageSizes) {
  start_daemon({"--max-receive-message-bytes", "65536", "--max-send-message-bytes", "65536",
                "--max-concurrent-runs", "1", "--threads-per-run", "1"});
  {  // A request over the receive limit is refused by gRPC before the handler sees it.
    std::string toml = tiny_scene(0.05);
    toml += "# " + std::string(100000, 'x') + "\n";
    const grpc::Status st = try_submit("huge", toml, false);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
    EXPECT_TRUE(mentions(st, "65536")) << st.error_message();
  }
  // 3000 particles: a full frame with velocities is about 100 kB.
  std::string big = tiny_scene(0.4, 0.2, 0, "big", 0.002);
  big.replace(big.find("n = 200"), 7, "n = 3000");
  big.replace(big.find("diameter = 10.0"), 15, "diameter = 24.0");
  big.replace(big.find("length = 8.0"), 12, "length = 24.0");
  submit("big", big, true);
  {
    v1::StreamSnapshotsRequest req;
    req.set_run_id("big");
    req.set_include_velocities(true);
    req.set_max_frames(1);
    auto ctx = context(60);
    auto reader = stub_->StreamSnapshots(ctx.get(), req);
    v1::Frame f;
    EXPECT_FALSE(reader->Read(&f));
    const grpc::Status st = reader->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_TRUE(mentions(st, "--max-send-message-bytes")) << st.error_message();
    EXPECT_TRUE(mentions(st, "fraction")) << st.error_message();
    EXPECT_TRUE(mentions(st, "max_message_bytes")) << st.error_message();
  }
  {  // Asked for in parts of up to 1 MiB, it comes in parts within the server's 64 KiB.
    v1::StreamSnapshotsRequest req;
    req.set_run_id("big");
    req.set_include_velocities(true);
    req.set_max_frames(1);
    req.set_max_message_bytes(1 << 20);
    auto ctx = context(60);
    auto reader = stub_->StreamSnapshots(ctx.get(), req);
    v1::Frame f;
    int messages = 0, particles = 0;
    std::uint32_t parts = 0;
    while (reader->Read(&f)) {
      parts = f.parts();
      EXPECT_LE(f.ByteSizeLong(), 65536u);
      EXPECT_EQ(f.part(), static_cast<std::uint32_t>(messages));
      ++messages;
      particles += f.id_size();
    }
    EXPECT_TRUE(reader->Finish().ok());
    EXPECT_GE(messages, 2);
    EXPECT_EQ(parts, static_cast<std::uint32_t>(messages));
    EXPECT_EQ(particles, 3000);
  }
  {  // A fifth of the particles fits one message.
    v1::StreamSnapshotsRequest req;
    req.set_run_id("big");
    req.set_fraction(0.2);
    req.set_max_frames(1);
    auto ctx = context(60);
    auto reader = stub_->StreamSnapshots(ctx.get(), req);
    v1::Frame f;
    EXPECT_TRUE(reader->Read(&f));
    EXPECT_EQ(f.parts(), 1u);
    EXPECT_FALSE(reader->Read(&f));
    EXPECT_TRUE(reader->Finish().ok());
  }
  {  // Cancel the long run; then its samples come in pages that fit the limit.
    v1::CancelRunRequest req;
    req.set_run_id("big");
    v1::RunInfo info;
    auto ctx = context(60);
    ASSERT_TRUE(stub_->CancelRun(ctx.get(), req, &info).ok());
  }
  submit("many", tiny_scene(1.0, 0.5, 0, "many", 0.002), true);  // 500 samples with profiles
  wait_for("many", {v1::RUN_STATE_FINISHED});
  {
    // All 500 at once would pass the 64 KiB send limit: the response is cut below it, marked
    // truncated, and paging on with since_step gives every sample once, in order.
    v1::GetSamplesRequest req;
    req.set_run_id("many");
    std::int64_t last = -1, total = 0;
    int pages = 0;
    for (bool more = true; more; ++pages) {
      v1::GetSamplesResponse resp;
      auto ctx = context();
      ASSERT_TRUE(stub_->GetSamples(ctx.get(), req, &resp).ok());
      EXPECT_LE(resp.ByteSizeLong(), 65536u);
      ASSERT_GT(resp.samples_size(), 0);
      for (const auto& s : resp.samples()) {
        EXPECT_GT(s.step(), last);
        last = s.step();
      }
      if (pages == 0) {
        EXPECT_EQ(resp.samples(0).step(), 0);  // unset since_step: from step 0
      }
      total += resp.samples_size();
      more = resp.truncated();
      req.set_since_step(last);
    }
    EXPECT_GT(pages, 1);
    EXPECT_EQ(total, get("many").samples());
    req.set_since_step(-1);
    req.set_max_samples(20);
    v1::GetSamplesResponse page;
    auto ctx2 = context();
    EXPECT_TRUE(stub_->GetSamples(ctx2.get(), req, &page).ok());
    EXPECT_EQ(page.samples_size(), 20);
  }
  {  // Artifact chunks are cut to fit the send limit whatever chunk_size asks for.
    v1::ListArtifactsRequest lreq;
    lreq.set_run_id("many");
    v1::ListArtifactsResponse arts;
    auto ctx = context();
    ASSERT_TRUE(stub_->ListArtifacts(ctx.get(), lreq, &arts).ok());
    std::string name;
    std::int64_t size = 0;
    for (const auto& a : arts.artifacts())
      if (a.size_bytes() > size) {
        size = a.size_bytes();
        name = a.name();
      }
    ASSERT_GT(size, 65536) << name;
    v1::FetchArtifactRequest req;
    req.set_run_id("many");
    req.set_name(name);
    req.set_chunk_size(4 << 20);
    auto ctx2 = context(60);
    auto reader = stub_->FetchArtifact(ctx2.get(), req);
    v1::ArtifactChunk chunk;
    std::int64_t got = 0;
    while (reader->Read(&chunk)) {
      got += static_cast<std::int64_t>(chunk.data().size());
      EXPECT_LE(chunk.ByteSizeLong(), 65536u);
    }
    EXPECT_TRUE(reader->Finish().ok());
    EXPECT_EQ(got, size);
  }
}

// A client with gRPC's default 4 MiB receive limit (the test stub has it) can submit a long
// particle list: the canonical scene echoed back would pass 4 MiB, so the response leaves it
// out and says so, and validate_only answers for the run id as a submit would.
TEST_F(LimitsTest, ResponsesFitADefaultClient) {
  start_daemon();
  v1::SubmitRunRequest req;
  req.set_run_id("long-list");
  req.set_validate_only(true);
  v1::SceneConfig& sc = *req.mutable_scene();
  sc.mutable_drum()->set_diameter(60);
  sc.mutable_drum()->set_length(400);
  sc.mutable_fill()->set_initial(v1::INITIAL_STATE_PARTICLE_LIST);
  for (int i = 0; i < 40000; ++i) {  // a loose grid, one grain per cell
    v1::ParticleSpec* p = sc.mutable_fill()->add_particles();
    p->mutable_r()->set_x(-20 + 2.0 * (i % 20));
    p->mutable_r()->set_y(-20 + 2.0 * ((i / 20) % 10));
    p->mutable_r()->set_z(1.5 + 1.9 * (i / 200));
    p->set_diameter(1.0);
  }
  ASSERT_LT(req.ByteSizeLong(), 4u << 20);
  v1::SubmitRunResponse resp;
  auto ctx = context(60);
  const grpc::Status st = stub_->SubmitRun(ctx.get(), req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_code() << " " << st.error_message();
  EXPECT_TRUE(resp.scene_toml().empty()) << resp.scene_toml().size() << " bytes";
  ASSERT_GT(resp.warnings_size(), 0);
  EXPECT_EQ(resp.warnings(resp.warnings_size() - 1).rfind("scene_toml:", 0), 0u)
      << resp.warnings(resp.warnings_size() - 1);
  // validate_only checks the run id too.
  req.set_run_id("Not A Valid Id");
  auto ctx2 = context(60);
  EXPECT_EQ(stub_->SubmitRun(ctx2.get(), req, &resp).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  submit("taken", tiny_scene(0.05), false);
  v1::SubmitRunRequest again;
  again.set_run_id("taken");
  again.set_scene_toml(tiny_scene(0.05));
  again.set_validate_only(true);
  auto ctx3 = context();
  EXPECT_EQ(stub_->SubmitRun(ctx3.get(), again, &resp).error_code(),
            grpc::StatusCode::ALREADY_EXISTS);
  // A number no enumerator names is refused, not taken for the default.
  again.set_run_id("enum");
  again.mutable_scene()->mutable_fill()->set_initial(static_cast<v1::InitialState>(99));
  auto ctx4 = context();
  const grpc::Status bad = stub_->SubmitRun(ctx4.get(), again, &resp);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(mentions(bad, "scene.fill.initial")) << bad.error_message();
  // ListRuns tokens are offsets the server gave, nothing else.
  for (const char* token : {"-1", "3abc", "x"}) {
    v1::ListRunsRequest l;
    l.set_page_token(token);
    v1::ListRunsResponse lr;
    auto c = context();
    EXPECT_EQ(stub_->ListRuns(c.get(), l, &lr).error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << token;
  }
}

TEST_F(LimitsTest, SnapshotRateCap) {
  start_daemon({"--max-snapshot-fps", "5", "--max-concurrent-runs", "1", "--threads-per-run", "1"});
  submit("frames", tiny_scene(40.0, 10.0, 0, "frames", 0.01), true);
  for (double fps : {6.0, 1000.0, -1.0, 1e-10}) {  // 1e-10: the period once overflowed
    v1::StreamSnapshotsRequest req;
    req.set_run_id("frames");
    req.set_max_frames_per_second(fps);
    const grpc::Status st = refused_stream(req);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << fps;
    if (fps > 5) {
      EXPECT_TRUE(mentions(st, "--max-snapshot-fps")) << st.error_message();
    }
  }
  // At the cap: no more than 5 frames a second however fast the run samples (100 a second).
  v1::StreamSnapshotsRequest req;
  req.set_run_id("frames");
  req.set_max_frames_per_second(5);
  req.set_fraction(0.1);
  auto ctx = context(30);
  auto reader = stub_->StreamSnapshots(ctx.get(), req);
  v1::Frame f;
  int frames = 0;
  const auto t0 = std::chrono::steady_clock::now();
  double seconds = 0;
  while (reader->Read(&f)) {
    ++frames;
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (seconds > 2.0) break;
  }
  ctx->TryCancel();
  const grpc::Status end = reader->Finish();
  std::cerr << frames << " frames in " << seconds << " s at a cap of 5/s (" << end.error_message()
            << "), run " << v1::RunState_Name(get("frames").state()) << "\n";
  EXPECT_GT(seconds, 1.5) << "the stream ended early";
  // The stream must deliver; how many frames a loaded machine's run produces in 2 s is not
  // this test's business (the cap below is).
  EXPECT_GE(frames, 1);
  EXPECT_LE(frames, 5 * seconds + 2);
  v1::CancelRunRequest c;
  c.set_run_id("frames");
  v1::RunInfo info;
  auto ctx2 = context(30);
  stub_->CancelRun(ctx2.get(), c, &info);
}

}  // namespace
