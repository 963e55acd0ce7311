// Integration tests: a real grancyld on 127.0.0.1, driven through the generated stubs.
// Scenes are tiny (D = 10, L = 8, 200 particles) so a run takes about a second.
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/descriptor_database.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "daemon_harness.hpp"
#include "grancyl/v1/grancyl.grpc.pb.h"
#include "grancyld_fixture.hpp"
#include "grpc/health/v1/health.grpc.pb.h"
#if GRANCYL_OWN_REFLECTION_V1  // else gRPC serves v1, and may not install its stubs
#include "grpc/reflection/v1/reflection.grpc.pb.h"
#endif
#include "reflection_list.grpc.pb.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = grancyl::v1;
using grancyl::test::context;
using grancyl::test::tiny_scene;

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Lists the services on reflection protocol Refl and describes each from reflection alone,
// with the files it imports (a client builds its descriptor pool from these alone).
template <class Refl, class Request, class Response>
void check_reflection(const std::shared_ptr<grpc::Channel>& channel) {
  SCOPED_TRACE(Refl::service_full_name());
  auto refl = Refl::NewStub(channel);
  auto ctx = context();
  auto stream = refl->ServerReflectionInfo(ctx.get());
  Request req;
  req.set_list_services("");
  ASSERT_TRUE(stream->Write(req));
  Response resp;
  ASSERT_TRUE(stream->Read(&resp));
  std::set<std::string> names;
  for (const auto& s : resp.list_services_response().service()) names.insert(s.name());
  for (const char* name :
       {"grancyl.v1.Grancyl", "grpc.health.v1.Health", "grpc.reflection.v1.ServerReflection",
        "grpc.reflection.v1alpha.ServerReflection"})
    EXPECT_TRUE(names.count(name)) << name;
  // grpcurl describes (and calls) grpc.health.v1.Health from reflection alone, so every
  // service listed must have its descriptor in the daemon, not only its name.
  for (const auto& symbol : names) {
    req.set_file_containing_symbol(symbol);
    ASSERT_TRUE(stream->Write(req));
    ASSERT_TRUE(stream->Read(&resp));
    EXPECT_FALSE(resp.has_error_response())
        << symbol << ": " << resp.error_response().error_message();
    EXPECT_GT(resp.file_descriptor_response().file_descriptor_proto_size(), 0) << symbol;
  }
  req.set_file_containing_symbol("grancyl.v1.Grancyl");
  ASSERT_TRUE(stream->Write(req));
  ASSERT_TRUE(stream->Read(&resp));
  std::vector<std::string> files;
  for (const auto& bytes : resp.file_descriptor_response().file_descriptor_proto()) {
    google::protobuf::FileDescriptorProto fd;
    ASSERT_TRUE(fd.ParseFromString(bytes));
    files.push_back(fd.name());
  }
  // The file that defines the symbol first: grpcurl takes the first file as the answer.
  ASSERT_FALSE(files.empty());
  EXPECT_EQ(files.front(), "grancyl/v1/grancyl.proto");
  EXPECT_NE(std::find(files.begin(), files.end(), "google/protobuf/timestamp.proto"), files.end());
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

class GrancyldTest : public grancyl::test::DaemonFixture {
 protected:
  // Two runs at once, one thread each: the queueing tests need a second worker.
  void start_daemon(std::vector<std::string> args = {"--max-concurrent-runs", "2",
                                                     "--threads-per-run", "1"}) {
    DaemonFixture::start_daemon(std::move(args));
  }

  // Downloads a whole artifact, in pieces of `piece` bytes, each piece its own call.
  std::string fetch(const std::string& id, const std::string& name, std::int64_t piece = 0) {
    std::string out;
    std::string etag;
    for (;;) {
      v1::FetchArtifactRequest req;
      req.set_run_id(id);
      req.set_name(name);
      req.set_offset(static_cast<std::int64_t>(out.size()));
      req.set_length(piece);
      req.set_chunk_size(4096);
      req.set_if_match(etag);
      auto ctx = context(30);
      auto reader = stub_->FetchArtifact(ctx.get(), req);
      v1::ArtifactChunk chunk;
      bool last = false;
      std::int64_t total = -1;
      while (reader->Read(&chunk)) {
        EXPECT_EQ(chunk.offset(), static_cast<std::int64_t>(out.size()));
        out += chunk.data();
        etag = chunk.etag();
        total = chunk.total_size();
        last = chunk.last();
      }
      const grpc::Status st = reader->Finish();
      EXPECT_TRUE(st.ok()) << st.error_message();
      if (!st.ok() || total < 0) return out;
      if (static_cast<std::int64_t>(out.size()) >= total) {
        EXPECT_TRUE(last);
        return out;
      }
    }
  }
};

TEST_F(GrancyldTest, HealthAndReflection) {
  start_daemon();
  // Started with --listen 127.0.0.1:0, it logs the address a client dials, not port 0.
  EXPECT_NE(daemon_->log().find("listening on " + daemon_->address() + " "), std::string::npos)
      << daemon_->log();
  auto health = grpc::health::v1::Health::NewStub(daemon_->channel());
  for (const std::string service : {"", "grancyl.v1.Grancyl"}) {
    grpc::health::v1::HealthCheckRequest req;
    req.set_service(service);
    grpc::health::v1::HealthCheckResponse resp;
    auto ctx = context();
    ASSERT_TRUE(health->Check(ctx.get(), req, &resp).ok()) << service;
    EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING) << service;
  }

  namespace alpha = grpc::reflection::v1alpha;
  check_reflection<alpha::ServerReflection, alpha::ServerReflectionRequest,
                   alpha::ServerReflectionResponse>(daemon_->channel());
#if GRANCYL_OWN_REFLECTION_V1
  namespace r1 = grpc::reflection::v1;
  check_reflection<r1::ServerReflection, r1::ServerReflectionRequest, r1::ServerReflectionResponse>(
      daemon_->channel());
#endif
}

#if GRANCYL_OWN_REFLECTION_V1

// What v1alpha's test messages do not have: by file name, by method, the errors, and a
// descriptor pool built from the answers alone that knows every method and message.
TEST_F(GrancyldTest, ReflectionV1AnswersWhatGrpcurlAsks) {
  start_daemon();
  namespace r1 = grpc::reflection::v1;
  auto refl = r1::ServerReflection::NewStub(daemon_->channel());
  auto ctx = context();
  auto stream = refl->ServerReflectionInfo(ctx.get());
  const auto ask = [&](const r1::ServerReflectionRequest& req) {
    r1::ServerReflectionResponse resp;
    EXPECT_TRUE(stream->Write(req));
    EXPECT_TRUE(stream->Read(&resp));
    EXPECT_EQ(resp.original_request().SerializeAsString(), req.SerializeAsString());
    return resp;
  };
  r1::ServerReflectionRequest req;
  req.set_host("example:1");
  req.set_file_by_filename("grancyl/v1/grancyl.proto");
  auto resp = ask(req);
  EXPECT_EQ(resp.valid_host(), "example:1");
  // The requested file first (grpcurl takes the first as the answer), then its imports.
  google::protobuf::SimpleDescriptorDatabase db;
  std::vector<std::string> names;
  for (const auto& bytes : resp.file_descriptor_response().file_descriptor_proto()) {
    google::protobuf::FileDescriptorProto fd;
    ASSERT_TRUE(fd.ParseFromString(bytes));
    names.push_back(fd.name());
    ASSERT_TRUE(db.Add(fd)) << fd.name();
  }
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "grancyl/v1/grancyl.proto");
  EXPECT_NE(std::find(names.begin(), names.end(), "google/protobuf/timestamp.proto"), names.end());
  google::protobuf::DescriptorPool pool(&db);
  const auto* service = pool.FindServiceByName("grancyl.v1.Grancyl");
  ASSERT_NE(service, nullptr);
  // Every method the daemon's own descriptor has, with the same request and response types.
  const auto* linked = v1::RunInfo::descriptor()->file()->FindServiceByName("Grancyl");
  ASSERT_NE(linked, nullptr);
  ASSERT_EQ(service->method_count(), linked->method_count());
  for (int i = 0; i < linked->method_count(); ++i) {
    const auto* m = service->FindMethodByName(linked->method(i)->name());
    ASSERT_NE(m, nullptr) << linked->method(i)->name();
    EXPECT_EQ(m->input_type()->full_name(), linked->method(i)->input_type()->full_name());
    EXPECT_EQ(m->output_type()->full_name(), linked->method(i)->output_type()->full_name());
    EXPECT_EQ(m->server_streaming(), linked->method(i)->server_streaming());
  }
  ASSERT_NE(service->FindMethodByName("SubmitRun"), nullptr);
  EXPECT_EQ(service->FindMethodByName("SubmitRun")->input_type()->full_name(),
            "grancyl.v1.SubmitRunRequest");
  // A method and a message find the same file.
  for (const std::string symbol : {"grancyl.v1.Grancyl.SubmitRun", "grancyl.v1.RunInfo"}) {
    req.set_file_containing_symbol(symbol);
    resp = ask(req);
    ASSERT_TRUE(resp.has_file_descriptor_response()) << symbol;
    google::protobuf::FileDescriptorProto first;
    const auto& files = resp.file_descriptor_response().file_descriptor_proto();
    ASSERT_FALSE(files.empty()) << symbol;
    ASSERT_TRUE(first.ParseFromString(files[0]));
    EXPECT_EQ(first.name(), "grancyl/v1/grancyl.proto") << symbol;
  }
  // Unknown names: NOT_FOUND in the stream, which goes on.
  req.set_file_containing_symbol("grancyl.v1.NoSuchThing");
  resp = ask(req);
  EXPECT_EQ(resp.error_response().error_code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  EXPECT_NE(resp.error_response().error_message().find("grancyl.v1.NoSuchThing"),
            std::string::npos);
  req.set_file_by_filename("no/such.proto");
  EXPECT_EQ(ask(req).error_response().error_code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  req.mutable_file_containing_extension()->set_containing_type("grancyl.v1.RunInfo");
  req.mutable_file_containing_extension()->set_extension_number(1000);
  EXPECT_EQ(ask(req).error_response().error_code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  req.set_all_extension_numbers_of_type("grancyl.v1.RunInfo");  // proto3: none
  resp = ask(req);
  ASSERT_TRUE(resp.has_all_extension_numbers_response());
  EXPECT_EQ(resp.all_extension_numbers_response().base_type_name(), "grancyl.v1.RunInfo");
  EXPECT_EQ(resp.all_extension_numbers_response().extension_number_size(), 0);
  req.set_all_extension_numbers_of_type("grancyl.v1.Nope");
  EXPECT_EQ(ask(req).error_response().error_code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  req.Clear();  // asks nothing
  EXPECT_EQ(ask(req).error_response().error_code(),
            static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}
#endif  // GRANCYL_OWN_REFLECTION_V1

TEST_F(GrancyldTest, InvalidRequestsMapToStatusCodes) {
  start_daemon();
  auto call_submit = [&](const v1::SubmitRunRequest& req) {
    v1::SubmitRunResponse resp;
    auto ctx = context();
    return stub_->SubmitRun(ctx.get(), req, &resp);
  };
  {  // Structured scene, drum too small: named by its proto field path.
    v1::SubmitRunRequest req;
    req.set_scene_toml(tiny_scene(0.5));
    req.mutable_scene()->mutable_drum()->set_diameter(1.0);
    const grpc::Status st = call_submit(req);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("scene.drum.diameter"), std::string::npos)
        << st.error_message();
    EXPECT_NE(st.error_message().find("range"), std::string::npos) << st.error_message();
  }
  {  // Structured only, a force-law coefficient out of range.
    v1::SubmitRunRequest req;
    req.mutable_scene()->mutable_fill()->set_n(100);
    req.mutable_scene()->mutable_force()->mutable_mu()->set_big_big(-1);
    const grpc::Status st = call_submit(req);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("scene.force.mu.big_big"), std::string::npos)
        << st.error_message();
  }
  {  // TOML: named by its TOML key.
    v1::SubmitRunRequest req;
    req.set_scene_toml("[fill]\nrho = 0.9\n");
    const grpc::Status st = call_submit(req);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("fill.rho"), std::string::npos) << st.error_message();
  }
  {  // No scene at all; a bad run id; path traversal through from_file.
    v1::SubmitRunRequest req;
    EXPECT_EQ(call_submit(req).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    req.set_scene_toml(tiny_scene(0.5));
    req.set_run_id("Bad_ID");
    const grpc::Status st = call_submit(req);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("run_id"), std::string::npos);
    req.set_run_id("");
    req.mutable_scene()->mutable_fill()->set_from_file("../../etc/passwd");
    const grpc::Status st2 = call_submit(req);
    EXPECT_EQ(st2.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st2.error_message().find("scene.fill.from_file"), std::string::npos)
        << st2.error_message();
  }
  {  // validate_only returns the canonical scene and creates nothing.
    v1::SubmitRunRequest req;
    req.set_scene_toml(tiny_scene(0.5));
    req.mutable_scene()->set_revolutions(0.25);
    req.set_validate_only(true);
    v1::SubmitRunResponse resp;
    auto ctx = context();
    ASSERT_TRUE(stub_->SubmitRun(ctx.get(), req, &resp).ok());
    EXPECT_NE(resp.scene_toml().find("revolutions = 0.25"), std::string::npos) << resp.scene_toml();
    EXPECT_TRUE(resp.run().run_id().empty());
  }

  const v1::RunInfo run = submit("states", tiny_scene(0.5), false);
  EXPECT_EQ(run.state(), v1::RUN_STATE_SUBMITTED);
  EXPECT_EQ(run.particle_count(), 200);
  {  // Taken id.
    v1::SubmitRunRequest req;
    req.set_run_id("states");
    req.set_scene_toml(tiny_scene(0.5));
    EXPECT_EQ(call_submit(req).error_code(), grpc::StatusCode::ALREADY_EXISTS);
  }
  v1::RunInfo info;
  {  // Illegal transitions: resume / checkpoint a run that never started.
    v1::ResumeRunRequest req;
    req.set_run_id("states");
    auto ctx = context();
    EXPECT_EQ(stub_->ResumeRun(ctx.get(), req, &info).error_code(),
              grpc::StatusCode::FAILED_PRECONDITION);
    v1::CheckpointRunRequest c;
    c.set_run_id("states");
    auto ctx2 = context();
    EXPECT_EQ(stub_->CheckpointRun(ctx2.get(), c, &info).error_code(),
              grpc::StatusCode::FAILED_PRECONDITION);
  }
  {  // Unknown run; malformed run id.
    v1::GetRunRequest req;
    req.set_run_id("no-such-run");
    auto ctx = context();
    EXPECT_EQ(stub_->GetRun(ctx.get(), req, &info).error_code(), grpc::StatusCode::NOT_FOUND);
    req.set_run_id("../x");
    auto ctx2 = context();
    EXPECT_EQ(stub_->GetRun(ctx2.get(), req, &info).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
    // Steering an unknown run is NOT_FOUND whatever the Omega (0 and NaN were once judged
    // first, INVALID_ARGUMENT); a known run with those is INVALID_ARGUMENT, not a state error.
    for (double omega : {0.3, 0.0, std::nan("")}) {
      v1::SetOmegaRequest steer;
      steer.set_run_id("no-such-run");
      steer.set_omega(omega);
      auto ctx3 = context();
      EXPECT_EQ(stub_->SetOmega(ctx3.get(), steer, &info).error_code(), grpc::StatusCode::NOT_FOUND)
          << omega;
      if (omega == 0.3) continue;
      steer.set_run_id("states");
      auto ctx4 = context();
      EXPECT_EQ(stub_->SetOmega(ctx4.get(), steer, &info).error_code(),
                grpc::StatusCode::INVALID_ARGUMENT)
          << omega;
    }
  }
  {  // Cancel, then everything but reading is illegal.
    v1::CancelRunRequest req;
    req.set_run_id("states");
    auto ctx = context();
    ASSERT_TRUE(stub_->CancelRun(ctx.get(), req, &info).ok());
    EXPECT_EQ(info.state(), v1::RUN_STATE_CANCELLED);
    auto ctx2 = context();
    EXPECT_EQ(stub_->CancelRun(ctx2.get(), req, &info).error_code(),
              grpc::StatusCode::FAILED_PRECONDITION);
    v1::StartRunRequest s;
    s.set_run_id("states");
    auto ctx3 = context();
    EXPECT_EQ(stub_->StartRun(ctx3.get(), s, &info).error_code(),
              grpc::StatusCode::FAILED_PRECONDITION);
  }
  {  // Artifact names that leave the run directory.
    for (const std::string name : {"../registry.sqlite3", "/etc/passwd", "a/../../b", ""}) {
      v1::FetchArtifactRequest req;
      req.set_run_id("states");
      req.set_name(name);
      auto ctx = context();
      auto reader = stub_->FetchArtifact(ctx.get(), req);
      v1::ArtifactChunk chunk;
      EXPECT_FALSE(reader->Read(&chunk));
      EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
    }
  }
}

TEST_F(GrancyldTest, RunLifecycle) {
  start_daemon();
  const std::string id = "life";
  submit(id, tiny_scene(0.5), false);
  {
    v1::StartRunRequest req;
    req.set_run_id(id);
    v1::RunInfo info;
    auto ctx = context();
    ASSERT_TRUE(stub_->StartRun(ctx.get(), req, &info).ok());
    EXPECT_TRUE(info.state() == v1::RUN_STATE_QUEUED || info.state() == v1::RUN_STATE_RUNNING);
  }
  // Watch a few samples arrive.
  std::vector<v1::Sample> watched;
  {
    v1::WatchSamplesRequest req;
    req.set_run_id(id);
    req.set_since_step(-1);
    auto ctx = context(60);
    auto reader = stub_->WatchSamples(ctx.get(), req);
    v1::Sample s;
    while (watched.size() < 2 && reader->Read(&s)) watched.push_back(s);
    ctx->TryCancel();
    reader->Finish();
  }
  ASSERT_EQ(watched.size(), 2u);
  EXPECT_LT(watched[0].step(), watched[1].step());

  v1::RunInfo info;
  {  // Pause (wait) and resume.
    v1::PauseRunRequest req;
    req.set_run_id(id);
    req.set_wait(true);
    auto ctx = context(30);
    const grpc::Status st = stub_->PauseRun(ctx.get(), req, &info);
    ASSERT_TRUE(st.ok() || st.error_code() == grpc::StatusCode::FAILED_PRECONDITION)
        << st.error_message();
  }
  const bool paused = info.state() == v1::RUN_STATE_PAUSED;
  if (paused) {
    const std::int64_t step = info.step();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    EXPECT_EQ(get(id).step(), step);                 // really stopped
    EXPECT_FALSE(info.latest_checkpoint().empty());  // pausing writes a checkpoint
    v1::ResumeRunRequest req;
    req.set_run_id(id);
    auto ctx = context();
    ASSERT_TRUE(stub_->ResumeRun(ctx.get(), req, &info).ok());
    v1::CheckpointRunRequest c;
    c.set_run_id(id);
    c.set_wait(true);
    wait_for(id, {v1::RUN_STATE_RUNNING, v1::RUN_STATE_FINISHED});
    auto ctx2 = context(30);
    const grpc::Status st = stub_->CheckpointRun(ctx2.get(), c, &info);
    EXPECT_TRUE(st.ok() || st.error_code() == grpc::StatusCode::FAILED_PRECONDITION)
        << st.error_message();
    // The wait ends with this request's checkpoint, not with an interval one (every 0.1
    // revolution here) that lands meanwhile, unless the run stopped stepping first.
    if (st.ok() && info.state() == v1::RUN_STATE_RUNNING) {
      bool requested = false;
      for (const auto& e : events(id))
        if (e.seq() <= info.last_event_seq() && e.kind() == v1::EVENT_KIND_CHECKPOINT &&
            e.message().ends_with("(requested)"))
          requested = true;
      EXPECT_TRUE(requested);
    }
  }
  {  // Steering is accepted while live and logged.
    v1::SetOmegaRequest req;
    req.set_run_id(id);
    req.set_omega(0.5);
    auto ctx = context();
    const grpc::Status st = stub_->SetOmega(ctx.get(), req, &info);
    EXPECT_TRUE(st.ok() || st.error_code() == grpc::StatusCode::FAILED_PRECONDITION)
        << st.error_message();
  }
  info = wait_for(id, {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  ASSERT_EQ(info.state(), v1::RUN_STATE_FINISHED) << info.last_error();
  EXPECT_GE(info.revolutions_done(), 0.5 - 1e-9);
  EXPECT_EQ(info.revolutions_planned(), 0.5);
  EXPECT_EQ(info.final_state_digest().size(), 64u);
  EXPECT_EQ(info.eta_seconds(), 0);

  // Samples: in step order, about revolutions / sample_interval of them.
  const std::vector<v1::Sample> all = samples(id);
  ASSERT_GE(all.size(), 9u);
  for (std::size_t i = 1; i < all.size(); ++i) EXPECT_LT(all[i - 1].step(), all[i].step());
  {
    v1::GetSamplesRequest req;
    req.set_run_id(id);
    req.set_latest_only(true);
    v1::GetSamplesResponse resp;
    auto ctx = context();
    ASSERT_TRUE(stub_->GetSamples(ctx.get(), req, &resp).ok());
    ASSERT_EQ(resp.samples_size(), 1);
    EXPECT_EQ(resp.samples(0).step(), all.back().step());
    EXPECT_EQ(resp.state(), v1::RUN_STATE_FINISHED);
  }

  // Events: seq 1, 2, 3, ... with the life of the run in them.
  const std::vector<v1::Event> evs = events(id);
  ASSERT_FALSE(evs.empty());
  std::set<v1::EventKind> kinds;
  for (std::size_t i = 0; i < evs.size(); ++i) {
    EXPECT_EQ(evs[i].seq(), static_cast<std::int64_t>(i + 1));
    kinds.insert(evs[i].kind());
  }
  EXPECT_TRUE(kinds.count(v1::EVENT_KIND_SUBMITTED));
  EXPECT_TRUE(kinds.count(v1::EVENT_KIND_QUEUED));
  EXPECT_TRUE(kinds.count(v1::EVENT_KIND_CHECKPOINT));
  EXPECT_TRUE(kinds.count(v1::EVENT_KIND_FINISHED));
  if (paused) {
    EXPECT_TRUE(kinds.count(v1::EVENT_KIND_PAUSED));
  }
  {  // WatchEvents replays the log after a seq and ends with the finished run.
    v1::WatchEventsRequest req;
    req.set_run_id(id);
    req.set_after_seq(2);
    auto ctx = context(30);
    auto reader = stub_->WatchEvents(ctx.get(), req);
    v1::Event e;
    std::vector<std::int64_t> seqs;
    while (reader->Read(&e)) seqs.push_back(e.seq());
    EXPECT_TRUE(reader->Finish().ok());
    ASSERT_EQ(seqs.size(), evs.size() - 2);
    EXPECT_EQ(seqs.front(), 3);
  }

  // ListRuns sees it.
  {
    v1::ListRunsRequest req;
    req.add_states(v1::RUN_STATE_FINISHED);
    v1::ListRunsResponse resp;
    auto ctx = context();
    ASSERT_TRUE(stub_->ListRuns(ctx.get(), req, &resp).ok());
    ASSERT_EQ(resp.runs_size(), 1);
    EXPECT_EQ(resp.runs(0).run_id(), id);
  }

  // Artifacts: the scene and at least one checkpoint; downloads match the files, also when
  // fetched in resumed pieces.
  v1::ListArtifactsResponse arts;
  {
    v1::ListArtifactsRequest req;
    req.set_run_id(id);
    auto ctx = context();
    ASSERT_TRUE(stub_->ListArtifacts(ctx.get(), req, &arts).ok());
  }
  bool scene = false, checkpoint = false;
  for (const v1::Artifact& a : arts.artifacts()) {
    scene |= a.kind() == v1::ARTIFACT_KIND_SCENE;
    checkpoint |= a.kind() == v1::ARTIFACT_KIND_CHECKPOINT;
    const std::string on_disk = read_file(data_dir() / "runs" / id / a.name());
    EXPECT_EQ(static_cast<std::int64_t>(on_disk.size()), a.size_bytes()) << a.name();
    const std::string whole = fetch(id, a.name());
    EXPECT_EQ(whole, on_disk) << a.name();
    if (a.size_bytes() > 10000) {
      EXPECT_EQ(fetch(id, a.name(), 7777), on_disk) << a.name();
    }
  }
  EXPECT_TRUE(scene);
  EXPECT_TRUE(checkpoint);
  {  // A stale etag is refused; an offset past the end is out of range.
    v1::FetchArtifactRequest req;
    req.set_run_id(id);
    req.set_name("scene.toml");
    req.set_if_match("0-0");
    auto ctx = context();
    auto reader = stub_->FetchArtifact(ctx.get(), req);
    v1::ArtifactChunk chunk;
    while (reader->Read(&chunk)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::FAILED_PRECONDITION);
    req.set_if_match("");
    req.set_offset(1 << 30);
    auto ctx2 = context();
    auto reader2 = stub_->FetchArtifact(ctx2.get(), req);
    while (reader2->Read(&chunk)) {
    }
    EXPECT_EQ(reader2->Finish().error_code(), grpc::StatusCode::OUT_OF_RANGE);
  }
}

// A finished run's last state outlives a daemon restart: the new process has no driver for
// it and reads the frame back from the run's newest checkpoint.
TEST_F(GrancyldTest, AFinishedRunStillHasAFrameAfterARestart) {
  start_daemon();
  submit("done", tiny_scene(0.2), true);
  const v1::RunInfo info = wait_for("done", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  ASSERT_EQ(info.state(), v1::RUN_STATE_FINISHED) << info.last_error();
  daemon_.reset();  // a clean stop
  start_daemon();
  v1::StreamSnapshotsRequest req;
  req.set_run_id("done");
  req.set_max_frames(1);
  auto ctx = context(60);
  auto reader = stub_->StreamSnapshots(ctx.get(), req);
  v1::Frame f;
  ASSERT_TRUE(reader->Read(&f)) << "no frame after the restart";
  EXPECT_EQ(f.step(), info.step());
  EXPECT_EQ(f.total_particles(), 200u);
  EXPECT_EQ(f.id_size(), 200);
  EXPECT_TRUE(reader->Finish().ok());
}

// A frame larger than max_message_bytes comes as consecutive parts that each fit and join back
// into exactly the frame sent whole; max_frames counts frames, not parts.
TEST_F(GrancyldTest, LargeFramesComeInPartsThatJoinBackIntoTheWholeFrame) {
  start_daemon();
  const std::string scene =
      "name = \"parts\"\nrevolutions = 0.02\nthreads = 1\n"
      "[drum]\ndiameter = 30.0\nlength = 24.0\nomega = 0.5\n"
      "[fill]\nn = 6000\nseed = 3\n[output]\nsample_interval = 0.01\n";
  submit("parts", scene, true);
  const v1::RunInfo info = wait_for("parts", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  ASSERT_EQ(info.state(), v1::RUN_STATE_FINISHED) << info.last_error();
  auto stream = [&](std::int64_t max_bytes) {
    v1::StreamSnapshotsRequest req;
    req.set_run_id("parts");
    req.set_max_frames(1);
    // One frame per 1000 s: paced per part, the stream would not end within its deadline.
    req.set_max_frames_per_second(0.001);
    req.set_include_velocities(true);
    req.set_max_message_bytes(max_bytes);
    auto ctx = context(60);
    auto reader = stub_->StreamSnapshots(ctx.get(), req);
    std::vector<v1::Frame> got;
    v1::Frame f;
    while (reader->Read(&f)) got.push_back(f);
    const grpc::Status st = reader->Finish();
    EXPECT_TRUE(st.ok()) << st.error_message();
    return got;
  };
  const std::vector<v1::Frame> whole = stream(0);  // not asked for parts: whole
  ASSERT_EQ(whole.size(), 1u);
  EXPECT_EQ(whole[0].parts(), 1u);
  ASSERT_EQ(whole[0].id_size(), 6000);
  ASSERT_GT(whole[0].ByteSizeLong(), 2u * (64 << 10));  // 6,000 x about 30 bytes
  const std::vector<v1::Frame> parts = stream(64 << 10);
  ASSERT_GE(parts.size(), 3u);
  v1::Frame joined = parts[0];
  for (std::size_t k = 0; k < parts.size(); ++k) {
    EXPECT_LE(parts[k].ByteSizeLong(), std::size_t{64 << 10});
    EXPECT_EQ(parts[k].part(), k);
    EXPECT_EQ(parts[k].parts(), parts.size());
    EXPECT_EQ(parts[k].step(), whole[0].step());
    if (k == 0) continue;
    joined.mutable_id()->MergeFrom(parts[k].id());
    joined.mutable_species()->append(parts[k].species());
    joined.mutable_diameter()->MergeFrom(parts[k].diameter());
    joined.mutable_x()->MergeFrom(parts[k].x());
    joined.mutable_y()->MergeFrom(parts[k].y());
    joined.mutable_z()->MergeFrom(parts[k].z());
    joined.mutable_vx()->MergeFrom(parts[k].vx());
    joined.mutable_vy()->MergeFrom(parts[k].vy());
    joined.mutable_vz()->MergeFrom(parts[k].vz());
  }
  joined.set_part(0);
  joined.set_parts(1);
  EXPECT_EQ(joined.SerializeAsString(), whole[0].SerializeAsString());

  // Larger than the server sends: capped at its send limit (64 MiB here), so one part.
  EXPECT_EQ(stream(std::int64_t{1} << 40).size(), 1u);
  // Out of range: negative, or below the floor of a part.
  for (const std::int64_t bad : {std::int64_t{1000}, std::int64_t{-1}}) {
    v1::StreamSnapshotsRequest req;
    req.set_run_id("parts");
    req.set_max_message_bytes(bad);
    const grpc::Status st = refused_stream(req);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << bad;
    EXPECT_NE(st.error_message().find("max_message_bytes"), std::string::npos)
        << st.error_message();
  }
}

TEST_F(GrancyldTest, SnapshotStreamDownsamples) {
  start_daemon();
  const std::string id = "frames";
  submit(id, tiny_scene(0.5), true);
  v1::StreamSnapshotsRequest req;
  req.set_run_id(id);
  req.set_fraction(0.5);
  req.set_encoding(v1::POSITION_ENCODING_UINT16);
  req.set_max_frames_per_second(50);
  req.set_include_velocities(true);
  auto ctx = context(120);
  auto reader = stub_->StreamSnapshots(ctx.get(), req);
  v1::Frame f;
  int frames = 0;
  std::set<std::uint32_t> ids_first;
  while (reader->Read(&f)) {
    ++frames;
    EXPECT_EQ(f.total_particles(), 200u);
    const int n = f.id_size();
    EXPECT_GT(n, 50);
    EXPECT_LT(n, 150);
    EXPECT_EQ(static_cast<int>(f.species().size()), n);
    EXPECT_EQ(static_cast<int>(f.xyz_u16().size()), 6 * n);
    EXPECT_EQ(f.vx_size(), n);
    EXPECT_EQ(f.x_size(), 0);
    EXPECT_EQ(f.drum_diameter(), 10.0);
    // Dequantised positions lie inside the drum.
    for (int k = 0; k < n; ++k) {
      auto q = [&](int axis) {
        const auto* b =
            reinterpret_cast<const unsigned char*>(f.xyz_u16().data()) + 6 * k + 2 * axis;
        return static_cast<double>(b[0] | (b[1] << 8));
      };
      const double x = f.quant_origin().x() + q(0) * f.quant_scale().x();
      const double y = f.quant_origin().y() + q(1) * f.quant_scale().y();
      const double z = f.quant_origin().z() + q(2) * f.quant_scale().z();
      EXPECT_LT(std::hypot(x, y), 5.0 + 1e-3);
      EXPECT_GE(z, -1e-3);
      EXPECT_LE(z, 8.0 + 1e-3);
    }
    // The same particles in every frame.
    std::set<std::uint32_t> ids(f.id().begin(), f.id().end());
    if (ids_first.empty()) ids_first = ids;
    EXPECT_EQ(ids, ids_first);
  }
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_GE(frames, 1);

  // Visible only, float32, one species, a slab: a frame of the finished run.
  v1::StreamSnapshotsRequest vis;
  vis.set_run_id(id);
  vis.set_visible_only(true);
  vis.add_species(v1::SPECIES_SMALL);
  vis.mutable_slab()->set_z_min(2);
  vis.mutable_slab()->set_z_max(6);
  vis.set_max_frames(1);
  auto ctx2 = context(30);
  auto reader2 = stub_->StreamSnapshots(ctx2.get(), vis);
  ASSERT_TRUE(reader2->Read(&f));
  EXPECT_TRUE(reader2->Finish().ok());
  EXPECT_GT(f.id_size(), 0);
  EXPECT_LT(f.id_size(), 200);
  EXPECT_EQ(f.x_size(), f.id_size());
  for (int k = 0; k < f.id_size(); ++k) {
    EXPECT_EQ(f.species()[k], 0);
    EXPECT_GE(f.z(k), 2.0f);
    EXPECT_LE(f.z(k), 6.0f);
  }
}

// A client that reads slowly gets fewer frames, told how many it missed; the run is not held up.
TEST_F(GrancyldTest, SlowSnapshotClientGetsFewerFrames) {
  start_daemon();
  const std::string id = "slow";
  submit(id, tiny_scene(2.0), true);
  // A viewer that wants fresh frames keeps little in flight: no BDP window growth, a small
  // HTTP/2 receive window. (Otherwise the transport buffers a few MB of frames first.)
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  args.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 4096);
  auto stub = v1::Grancyl::NewStub(grpc::CreateCustomChannel(
      "127.0.0.1:" + std::to_string(daemon_->port()), grpc::InsecureChannelCredentials(), args));
  v1::StreamSnapshotsRequest req;
  req.set_run_id(id);
  req.set_include_velocities(true);
  req.set_max_frames_per_second(60);
  auto ctx = context(120);
  auto reader = stub->StreamSnapshots(ctx.get(), req);
  v1::Frame f;
  int frames = 0;
  std::uint64_t dropped = 0;
  std::int64_t last_step = -1;
  while (reader->Read(&f)) {
    ++frames;
    dropped += f.frames_dropped();
    EXPECT_GT(f.step(), last_step);
    last_step = f.step();
    std::this_thread::sleep_for(std::chrono::milliseconds(250));  // a slow viewer
  }
  EXPECT_TRUE(reader->Finish().ok());
  const v1::RunInfo info = get(id);
  EXPECT_EQ(info.state(), v1::RUN_STATE_FINISHED);
  EXPECT_EQ(last_step, info.step());  // the stream ends with the final state
  const auto n = samples(id).size();  // one frame per sample was produced
  std::cerr << "slow client: " << frames << " frames received, " << dropped << " dropped, of " << n
            << " produced\n";
  EXPECT_LT(static_cast<std::size_t>(frames), n);
  EXPECT_GT(dropped, 0u);
  EXPECT_LE(frames + dropped, n);
}

TEST_F(GrancyldTest, RiskySettingsAreWarningsInTheEventLog) {
  // A scene that validates but is likely to blow up is accepted, and the run's event log says
  // why at submission: k_n = 100 lets one big grain's weight compress a contact by 37 % of d_s
  // (the blow-up bound is 50 %). The tiny scene's Fr = 0.5^2 * 10 / 10 = 0.25 warns as well.
  start_daemon();
  v1::SubmitRunRequest req;
  req.set_run_id("soft");
  req.set_scene_toml(tiny_scene(0.5) + "[forces]\nk_n = 100.0\n");
  v1::SubmitRunResponse resp;
  auto ctx = context();
  ASSERT_TRUE(stub_->SubmitRun(ctx.get(), req, &resp).ok());
  submit("plain", tiny_scene(0.5), false);
  auto warnings = [&](const std::string& id) {
    std::vector<std::string> out;
    for (const auto& e : events(id))
      if (e.kind() == v1::EVENT_KIND_WARNING) out.push_back(e.message());
    return out;
  };
  auto mentions = [](const std::vector<std::string>& msgs, const std::string& what) {
    return std::any_of(msgs.begin(), msgs.end(),
                       [&](const std::string& m) { return m.find(what) != std::string::npos; });
  };
  const auto soft = warnings("soft"), plain = warnings("plain");
  EXPECT_TRUE(mentions(soft, "forces.k_n: k_n = 100 is soft for the heavier grains"));
  EXPECT_TRUE(mentions(soft, "drum.omega: Froude number 0.250"));
  EXPECT_FALSE(mentions(plain, "forces.k_n"));
  EXPECT_TRUE(mentions(plain, "drum.omega"));
  // The submission's response carries the same warnings.
  const std::vector<std::string> answered(resp.warnings().begin(), resp.warnings().end());
  EXPECT_EQ(answered, soft);
  EXPECT_FALSE(mentions(plain, "output:"));
  // A run whose files outgrow the data directory's disk: 10^9 revolutions with a frame at
  // every sample (about 10^11 frames of 200 grains: exabytes).
  v1::SubmitRunRequest huge;
  huge.set_scene_toml(tiny_scene(1e9, 1e6, 1, "huge", 0.01));
  huge.set_validate_only(true);
  v1::SubmitRunResponse answer;
  auto ctx2 = context();
  ASSERT_TRUE(stub_->SubmitRun(ctx2.get(), huge, &answer).ok());
  const std::vector<std::string> disk(answer.warnings().begin(), answer.warnings().end());
  EXPECT_TRUE(mentions(disk, "output: the run's files need about "))
      << ::testing::PrintToString(disk);
  EXPECT_TRUE(mentions(disk, "free: the run pauses when it is full"));
}

TEST_F(GrancyldTest, QueueAndLimits) {
  start_daemon({"--max-concurrent-runs", "1", "--threads-per-run", "1", "--max-queued-runs", "1",
                "--max-particles", "1000"});
  submit("q1", tiny_scene(20.0), true);  // long enough to hold the only worker
  wait_for("q1", {v1::RUN_STATE_RUNNING});
  const v1::RunInfo q2 = submit("q2", tiny_scene(0.5), true);
  EXPECT_EQ(q2.state(), v1::RUN_STATE_QUEUED);
  EXPECT_EQ(q2.queue_position(), 1);
  v1::SubmitRunRequest req;
  req.set_run_id("q3");
  req.set_scene_toml(tiny_scene(0.5));
  req.set_start(true);
  v1::SubmitRunResponse resp;
  auto ctx = context();
  EXPECT_EQ(stub_->SubmitRun(ctx.get(), req, &resp).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  // Too many particles for this server.
  req.set_run_id("big");
  req.set_start(false);
  req.mutable_scene()->mutable_fill()->set_n(5000);
  req.mutable_scene()->mutable_drum()->set_diameter(30);
  req.mutable_scene()->mutable_drum()->set_length(30);
  auto ctx2 = context();
  EXPECT_EQ(stub_->SubmitRun(ctx2.get(), req, &resp).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  // Pausing the queued run takes it out of the queue.
  v1::PauseRunRequest p;
  p.set_run_id("q2");
  v1::RunInfo info;
  auto ctx3 = context();
  ASSERT_TRUE(stub_->PauseRun(ctx3.get(), p, &info).ok());
  EXPECT_EQ(info.state(), v1::RUN_STATE_PAUSED);
  v1::CancelRunRequest c;
  c.set_run_id("q1");
  auto ctx4 = context(30);
  ASSERT_TRUE(stub_->CancelRun(ctx4.get(), c, &info).ok());
  EXPECT_EQ(info.state(), v1::RUN_STATE_CANCELLED);
}

TEST_F(GrancyldTest, SigtermInterruptsAndRestartResumes) {
  start_daemon();
  submit("term", tiny_scene(1.0, 0.2), true);
  wait_for("term", {v1::RUN_STATE_RUNNING});
  // Let it take a sample or two, then stop the daemon politely.
  for (int i = 0; i < 500 && get("term").samples() < 2; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(daemon_->terminate(), 0) << daemon_->log();
  const std::string log = daemon_->log();
  start_daemon();
  const std::vector<v1::Event> evs = events("term");
  std::set<v1::EventKind> kinds;
  for (const auto& e : evs) kinds.insert(e.kind());
  const v1::RunInfo info = wait_for("term", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  EXPECT_EQ(info.state(), v1::RUN_STATE_FINISHED) << info.last_error();
  if (kinds.count(v1::EVENT_KIND_INTERRUPTED) == 0) {
    // The run outran the signal; nothing left to check.
    EXPECT_NE(log.find("finished"), std::string::npos) << log;
    return;
  }
  EXPECT_TRUE(kinds.count(v1::EVENT_KIND_RECOVERED));
}

TEST_F(GrancyldTest, AHangupStopsTheDaemonAsPolitelyAsSigterm) {
  // grancyld started by hand dies with its terminal: that must checkpoint, not kill the runs.
  start_daemon();
  submit("hup", tiny_scene(50.0, 0.2), true);
  wait_for("hup", {v1::RUN_STATE_RUNNING});
  for (int i = 0; i < 500 && get("hup").samples() < 2; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(daemon_->terminate(SIGHUP), 0) << daemon_->log();
  EXPECT_NE(daemon_->log().find("checkpointing and pausing running runs"), std::string::npos)
      << daemon_->log();
  start_daemon();
  std::set<v1::EventKind> kinds;
  for (const auto& e : events("hup")) kinds.insert(e.kind());
  EXPECT_TRUE(kinds.count(v1::EVENT_KIND_INTERRUPTED));
}

// Streams watching a run at SIGTERM see it interrupted: the INTERRUPTED event and state come
// before the stream ends, and a stop_when_idle stream ends with OK, not UNAVAILABLE (which
// it once got at the signal, before the run had paused).
TEST_F(GrancyldTest, StreamsSeeTheInterruptionBeforeShutdownEndsThem) {
  start_daemon();
  submit("watched", tiny_scene(500.0, 50.0), true);
  wait_for("watched", {v1::RUN_STATE_RUNNING});
  for (int i = 0; i < 1000 && get("watched").samples() < 2; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  v1::WatchEventsRequest ereq;
  ereq.set_run_id("watched");
  ereq.set_stop_when_idle(true);
  v1::WatchSamplesRequest sreq;
  sreq.set_run_id("watched");
  sreq.set_stop_when_idle(true);
  sreq.set_omit_profiles(true);
  auto ectx = context(60), sctx = context(60);
  auto events = stub_->WatchEvents(ectx.get(), ereq);
  auto samples = stub_->WatchSamples(sctx.get(), sreq);
  // Both streams open at the server before the signal: each has sent its first backlog item.
  std::vector<v1::Event> seen(1);
  v1::Sample first;
  ASSERT_TRUE(events->Read(&seen[0]));
  ASSERT_TRUE(samples->Read(&first));
  std::thread reader([&] {
    v1::Event e;
    while (events->Read(&e)) seen.push_back(e);
  });
  std::thread drain([&] {
    v1::Sample s;
    while (samples->Read(&s)) {
    }
  });
  EXPECT_EQ(daemon_->terminate(), 0) << daemon_->log();
  reader.join();
  drain.join();
  const grpc::Status est = events->Finish(), sst = samples->Finish();
  EXPECT_TRUE(est.ok()) << est.error_code() << " " << est.error_message();
  EXPECT_TRUE(sst.ok()) << sst.error_code() << " " << sst.error_message();
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back().kind(), v1::EVENT_KIND_INTERRUPTED);
}

// A run whose checkpoints cannot be read (all damaged, or unreadable for now) is paused, not
// failed for good: once a checkpoint is restored, ResumeRun continues it from there.
TEST_F(GrancyldTest, UnreadableCheckpointsPauseTheRunUntilOneIsRestored) {
  start_daemon();
  submit("lost", tiny_scene(5.0, 0.1), true);
  for (int i = 0; i < 1000 && get("lost").samples() < 3; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  v1::PauseRunRequest pause;
  pause.set_run_id("lost");
  pause.set_wait(true);
  v1::RunInfo info;
  auto ctx = context(60);
  ASSERT_TRUE(stub_->PauseRun(ctx.get(), pause, &info).ok());
  ASSERT_EQ(info.state(), v1::RUN_STATE_PAUSED);
  // A new daemon: the run is rebuilt from its files when resumed (a paused run's driver would
  // otherwise go on in memory).
  EXPECT_EQ(daemon_->terminate(), 0);
  start_daemon();
  const fs::path ckpts = data_dir() / "runs" / "lost" / "checkpoints";
  std::vector<std::pair<fs::path, std::string>> saved;
  for (const auto& f : fs::directory_iterator(ckpts)) {
    saved.emplace_back(f.path(), read_file(f.path()));
    std::ofstream(f.path(), std::ios::binary | std::ios::trunc) << "damaged";
  }
  ASSERT_FALSE(saved.empty());
  const auto resume = [&] {
    v1::ResumeRunRequest req;
    req.set_run_id("lost");
    auto c = context();
    const grpc::Status st = stub_->ResumeRun(c.get(), req, &info);
    ASSERT_TRUE(st.ok()) << st.error_message();
  };
  resume();
  const v1::RunInfo paused = wait_for("lost", {v1::RUN_STATE_PAUSED, v1::RUN_STATE_FAILED});
  EXPECT_EQ(paused.state(), v1::RUN_STATE_PAUSED);
  EXPECT_NE(paused.last_error().find("none can be read"), std::string::npos) << paused.last_error();
  for (const auto& [file, bytes] : saved) std::ofstream(file, std::ios::binary) << bytes;
  resume();
  const v1::RunInfo done = wait_for("lost", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  EXPECT_EQ(done.state(), v1::RUN_STATE_FINISHED) << done.last_error();
  bool resumed = false;
  for (const auto& e : events("lost"))
    resumed |= e.kind() == v1::EVENT_KIND_RESUMED && e.message().starts_with("resumed from");
  EXPECT_TRUE(resumed);
}

// A pause that cannot complete before the call's deadline is answered by the server, in time
// and with its own message, rather than left to the client's DEADLINE_EXCEEDED.
TEST_F(GrancyldTest, AWaitThatRunsOutOfTimeSaysSo) {
  start_daemon({"--max-concurrent-runs", "1", "--threads-per-run", "1"});
  std::string scene = tiny_scene(50.0, 20.0, 0, "big");
  scene.replace(scene.find("diameter = 10.0"), 15, "diameter = 40.0");
  scene.replace(scene.find("length = 8.0"), 12, "length = 40.0");
  scene.replace(scene.find("n = 200"), 7, "n = 20000");
  submit("slow", scene, true);
  wait_for("slow", {v1::RUN_STATE_RUNNING});  // (its driver may still be being built)
  v1::PauseRunRequest req;
  req.set_run_id("slow");
  req.set_wait(true);
  v1::RunInfo info;
  auto ctx = context(0.1);  // shorter than the 20,000-grain run takes to build and pause
  const grpc::Status st = stub_->PauseRun(ctx.get(), req, &info);
  if (st.ok()) {
    EXPECT_EQ(info.state(), v1::RUN_STATE_PAUSED);  // it made it after all
  } else {
    EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
    EXPECT_NE(st.error_message().find("still pausing"), std::string::npos) << st.error_message();
  }
  EXPECT_EQ(wait_for("slow", {v1::RUN_STATE_PAUSED}).state(), v1::RUN_STATE_PAUSED);
}

// The default --data-dir is relative (grancyl-data): the artifact names in events and RunInfo
// must still be the run directory's own ("checkpoints/ckpt-...h5"), which FetchArtifact takes.
// They once carried the data directory's path ("data/runs/ID/checkpoints/...").
TEST_F(GrancyldTest, ARelativeDataDirectoryStillGivesArtifactNames) {
  // Under the test's working directory, as a user's "grancyl-data" is (a path up through ".."
  // happened to give the right names); the daemon runs in this process's directory.
  // The daemon's port file and log go beside the data directory, so inside `top` too.
  const std::filesystem::path top = "grancyld-relative-" + std::to_string(::getpid());
  const std::filesystem::path rel = top / "data";
  std::filesystem::remove_all(top);
  struct Cleanup {  // the daemon stops before its directory goes
    std::filesystem::path dir;
    std::unique_ptr<grancyl::test::Daemon>& daemon;
    ~Cleanup() {
      daemon.reset();
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } cleanup{top, daemon_};
  daemon_ = std::make_unique<grancyl::test::Daemon>(
      rel, std::vector<std::string>{"--max-concurrent-runs", "1", "--threads-per-run", "1"});
  stub_ = v1::Grancyl::NewStub(daemon_->channel());
  submit("rel", tiny_scene(0.3), true);
  const v1::RunInfo info = wait_for("rel", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  ASSERT_EQ(info.state(), v1::RUN_STATE_FINISHED) << info.last_error();
  EXPECT_TRUE(info.latest_checkpoint().starts_with("checkpoints/ckpt-"))
      << info.latest_checkpoint();
  int checkpoints = 0;
  for (const auto& e : events("rel"))
    if (e.kind() == v1::EVENT_KIND_CHECKPOINT) {
      ++checkpoints;
      EXPECT_TRUE(e.message().starts_with("checkpoints/ckpt-")) << e.message();
    }
  EXPECT_GE(checkpoints, 2);
  v1::ListArtifactsRequest req;
  req.set_run_id("rel");
  v1::ListArtifactsResponse arts;
  auto ctx = context();
  ASSERT_TRUE(stub_->ListArtifacts(ctx.get(), req, &arts).ok());
  bool listed = false;
  for (const auto& a : arts.artifacts()) listed = listed || a.name() == info.latest_checkpoint();
  EXPECT_TRUE(listed) << info.latest_checkpoint() << " is not among the run's artifacts";
}

// A steer made after the newest checkpoint outlives a crash: the restarted run turns at the
// steered Omega, not at the one the checkpoint holds (which an earlier steer had set), and a
// steer the checkpoint already holds is not applied (nor logged) again.
TEST_F(GrancyldTest, ASteerAfterTheLastCheckpointSurvivesACrash) {
  const std::vector<std::string> args = {"--max-concurrent-runs", "1", "--threads-per-run", "1"};
  start_daemon(args);
  submit("steer", tiny_scene(50.0, 20.0), true);  // long, no interval checkpoint soon
  wait_for("steer", {v1::RUN_STATE_RUNNING});
  // Stepping already: a pause before the first step writes no checkpoint (nothing to keep),
  // and the resume below would then start afresh, with no "resumed from" event to check.
  for (int i = 0; i < 1000 && get("steer").samples() < 2; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  v1::RunInfo info;
  const auto steer = [&](double omega) {
    v1::SetOmegaRequest req;
    req.set_run_id("steer");
    req.set_omega(omega);
    auto ctx = context();
    const grpc::Status st = stub_->SetOmega(ctx.get(), req, &info);
    ASSERT_TRUE(st.ok()) << st.error_message();
  };
  steer(0.7);
  {  // The pause's checkpoint holds Omega = 0.7 (a steer is applied before a pause).
    v1::PauseRunRequest req;
    req.set_run_id("steer");
    req.set_wait(true);
    auto ctx = context(60);
    ASSERT_TRUE(stub_->PauseRun(ctx.get(), req, &info).ok());
    ASSERT_EQ(info.state(), v1::RUN_STATE_PAUSED);
  }
  steer(0.5);  // back to the scene's Omega, after the checkpoint
  daemon_->kill9();
  start_daemon(args);
  {
    v1::ResumeRunRequest req;
    req.set_run_id("steer");
    auto ctx = context();
    ASSERT_TRUE(stub_->ResumeRun(ctx.get(), req, &info).ok());
  }
  const auto changes = [&] {
    std::vector<std::string> out;
    for (const auto& e : events("steer"))
      if (e.message().starts_with("omega changed")) out.push_back(e.message());
    return out;
  };
  const auto resumed_event = [&] {
    for (const auto& e : events("steer"))
      if (e.kind() == v1::EVENT_KIND_RESUMED && e.step() > 0) return true;
    return false;
  };
  // The Omega change at the resume is logged as the driver is built, the RESUMED event when
  // it starts stepping: wait for both.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while ((changes().size() < 2 || !resumed_event()) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const std::vector<std::string> got = changes();
  if (got.size() != 2u)
    for (const auto& e : events("steer"))
      ADD_FAILURE() << e.kind() << " " << e.step() << " " << e.message();
  ASSERT_EQ(got.size(), 2u) << (got.empty() ? "none" : got.front());
  EXPECT_EQ(got[0], "omega changed from 0.5 to 0.7");
  EXPECT_EQ(got[1].rfind("omega changed from 0.7 to 0.5", 0), 0u) << got[1];
  EXPECT_EQ(get("steer").omega(), 0.5);
  // The resume event names the checkpoint as an artifact, not by the server's path.
  bool resumed = false;
  for (const auto& e : events("steer"))
    if (e.message().starts_with("resumed from ")) {
      resumed = true;
      EXPECT_EQ(e.message().rfind("resumed from checkpoints/", 0), 0u) << e.message();
    }
  EXPECT_TRUE(resumed);
  v1::CancelRunRequest cancel;
  cancel.set_run_id("steer");
  auto ctx = context(60);
  EXPECT_TRUE(stub_->CancelRun(ctx.get(), cancel, &info).ok());
}

// A steer before the run has a driver (submitted, not started) sets the Omega it starts at:
// once it was also applied at step 0 as a change "from 0.6 to 0.6", with a checkpoint.
TEST_F(GrancyldTest, ASteerBeforeTheStartIsTheOmegaItStartsAt) {
  start_daemon();
  submit("early", tiny_scene(0.2, 1.0), false);  // Omega 0.5 in the scene
  v1::SetOmegaRequest req;
  req.set_run_id("early");
  v1::RunInfo info;
  for (const double omega : {-0.3, 0.6}) {
    req.set_omega(omega);
    auto ctx = context();
    ASSERT_TRUE(stub_->SetOmega(ctx.get(), req, &info).ok());
  }
  v1::StartRunRequest start;
  start.set_run_id("early");
  auto ctx = context();
  ASSERT_TRUE(stub_->StartRun(ctx.get(), start, &info).ok());
  info = wait_for("early", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  ASSERT_EQ(info.state(), v1::RUN_STATE_FINISHED) << info.last_error();
  // 0.2 revolutions at Omega = 0.6 and dt = 0.005: 2 pi 0.2 / (0.6 dt) = 418.9, so 419 steps.
  EXPECT_EQ(info.step(), 419);
  for (const auto& e : events("early")) {
    EXPECT_FALSE(e.message().starts_with("omega changed")) << e.message();
    EXPECT_EQ(e.message().find("(steer)"), std::string::npos) << e.message();
  }
}

// kill -9 mid-run; after a restart the run resumes from its last checkpoint by itself and ends
// in exactly the state of an uninterrupted run of the same scene.
TEST_F(GrancyldTest, CrashRecoveryIsExact) {
  const std::string scene = tiny_scene(1.0, 0.1);
  start_daemon({"--max-concurrent-runs", "1", "--threads-per-run", "1"});
  submit("reference", scene, true);
  const v1::RunInfo ref = wait_for("reference", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  ASSERT_EQ(ref.state(), v1::RUN_STATE_FINISHED) << ref.last_error();
  const std::vector<v1::Sample> ref_samples = samples("reference");

  submit("crash", scene, true);
  // Wait for two checkpoints, then kill the daemon between checkpoints.
  {
    v1::WatchEventsRequest req;
    req.set_run_id("crash");
    auto ctx = context(120);
    auto reader = stub_->WatchEvents(ctx.get(), req);
    v1::Event e;
    int checkpoints = 0;
    while (checkpoints < 2 && reader->Read(&e))
      if (e.kind() == v1::EVENT_KIND_CHECKPOINT) ++checkpoints;
    ASSERT_EQ(checkpoints, 2);
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    daemon_->kill9();
    ctx->TryCancel();
    reader->Finish();
  }
  start_daemon({"--max-concurrent-runs", "1", "--threads-per-run", "1"});
  const v1::RunInfo got = wait_for("crash", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  ASSERT_EQ(got.state(), v1::RUN_STATE_FINISHED) << got.last_error();
  std::set<v1::EventKind> kinds;
  for (const auto& e : events("crash")) kinds.insert(e.kind());
  EXPECT_TRUE(kinds.count(v1::EVENT_KIND_RECOVERED)) << "the kill came after the run finished";

  EXPECT_EQ(got.step(), ref.step());
  EXPECT_EQ(got.final_state_digest(), ref.final_state_digest());
  const std::vector<v1::Sample> got_samples = samples("crash");
  ASSERT_EQ(got_samples.size(), ref_samples.size());
  for (std::size_t i = 0; i < got_samples.size(); ++i) {
    EXPECT_EQ(got_samples[i].step(), ref_samples[i].step());
    EXPECT_EQ(got_samples[i].s_a(), ref_samples[i].s_a()) << "sample " << i;
    EXPECT_EQ(got_samples[i].s_r(), ref_samples[i].s_r()) << "sample " << i;
    EXPECT_EQ(got_samples[i].kinetic_energy(), ref_samples[i].kinetic_energy()) << "sample " << i;
  }
}

}  // namespace
