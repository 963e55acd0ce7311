// Access control and name validation of a real grancyld: TLS (server and client
// certificates, made with openssl at test time), bearer tokens, unauthenticated health
// checks, tokens kept out of the log, and path traversal through every RPC that takes a name.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "grancyld_fixture.hpp"
#include "grpc/health/v1/health.grpc.pb.h"
#if GRANCYL_OWN_REFLECTION_V1
#include "grpc/reflection/v1/reflection.grpc.pb.h"
#endif
#include "reflection_list.grpc.pb.h"
#include "test_pki.hpp"

namespace {

namespace fs = std::filesystem;
namespace v1 = grancyl::v1;
using grancyl::test::context;
using grancyl::test::DaemonFixture;
using grancyl::test::tiny_scene;

const std::string kToken1 = "alpha-7Fq2-token";
const std::string kToken2 = "beta-9Zx4-token";

std::unique_ptr<grpc::ClientContext> ctx_with(const std::string& token, double seconds = 10) {
  auto ctx = context(seconds);
  if (!token.empty()) ctx->AddMetadata("authorization", "Bearer " + token);
  return ctx;
}

std::shared_ptr<grpc::ChannelCredentials> tls(const fs::path& ca, const fs::path& cert = {},
                                              const fs::path& key = {}) {
  grpc::SslCredentialsOptions o;
  o.pem_root_certs = grancyl::test::slurp(ca);
  if (!cert.empty()) {
    o.pem_cert_chain = grancyl::test::slurp(cert);
    o.pem_private_key = grancyl::test::slurp(key);
  }
  return grpc::SslCredentials(o);
}

grpc::Status list_runs(v1::Grancyl::Stub& stub, const std::string& token) {
  v1::ListRunsRequest req;
  v1::ListRunsResponse resp;
  auto ctx = ctx_with(token);
  return stub.ListRuns(ctx.get(), req, &resp);
}

grpc::Status watch_events_status(v1::Grancyl::Stub& stub, const std::string& token) {
  v1::WatchEventsRequest req;
  req.set_run_id("no-such-run");
  auto ctx = ctx_with(token);
  auto reader = stub.WatchEvents(ctx.get(), req);
  v1::Event e;
  while (reader->Read(&e)) {
  }
  return reader->Finish();
}

// One list_services on reflection protocol Refl (a namespace's ServerReflection service).
template <class Refl, class Request, class Response>
grpc::Status reflection_status(const std::shared_ptr<grpc::Channel>& ch, const std::string& token) {
  auto refl = Refl::NewStub(ch);
  auto ctx = ctx_with(token);
  auto stream = refl->ServerReflectionInfo(ctx.get());
  Request req;
  req.set_list_services("");
  Response resp;
  const bool got = stream->Write(req) && stream->Read(&resp);
  stream->WritesDone();
  const grpc::Status st = stream->Finish();
  if (st.ok() && !got) return {grpc::StatusCode::UNKNOWN, "no reflection answer"};
  return st;
}

grpc::Status reflection_v1alpha_status(const std::shared_ptr<grpc::Channel>& ch,
                                       const std::string& token) {
  namespace r = grpc::reflection::v1alpha;
  return reflection_status<r::ServerReflection, r::ServerReflectionRequest,
                           r::ServerReflectionResponse>(ch, token);
}

#if GRANCYL_OWN_REFLECTION_V1
grpc::Status reflection_v1_status(const std::shared_ptr<grpc::Channel>& ch,
                                  const std::string& token) {
  namespace r = grpc::reflection::v1;
  return reflection_status<r::ServerReflection, r::ServerReflectionRequest,
                           r::ServerReflectionResponse>(ch, token);
}
#endif

bool serving(const std::shared_ptr<grpc::Channel>& ch) {
  auto health = grpc::health::v1::Health::NewStub(ch);
  grpc::health::v1::HealthCheckRequest req;
  grpc::health::v1::HealthCheckResponse resp;
  auto ctx = context(5);  // no token
  return health->Check(ctx.get(), req, &resp).ok() &&
         resp.status() == grpc::health::v1::HealthCheckResponse::SERVING;
}

class SecurityTest : public DaemonFixture {
 protected:
  void SetUp() override {
    pki_ = grancyl::test::make_test_pki(tmp_.path() / "pki");
    std::ofstream t(tmp_.path() / "tokens");
    t << "# grancyld tokens\n" << kToken1 << "\n\n  " << kToken2 << "  \n";
    t.close();
    fs::permissions(tmp_.path() / "tokens", fs::perms::owner_read | fs::perms::owner_write);
  }
  std::string tokens() const { return (tmp_.path() / "tokens").string(); }
  grancyl::test::TestPki pki_;
};

TEST_F(SecurityTest, TlsWithTokens) {
  if (!pki_.ok) GTEST_SKIP() << pki_.error;
  start_daemon({"--tls-cert", pki_.server_cert.string(), "--tls-key", pki_.server_key.string(),
                "--token-file", tokens()},
               tls(pki_.ca));
  // The harness's start-up health check carried no token: health checks need none.
  EXPECT_TRUE(serving(daemon_->channel()));

  // TLS with the right CA: the right tokens pass, a missing or wrong one does not.
  EXPECT_TRUE(list_runs(*stub_, kToken1).ok());
  EXPECT_TRUE(list_runs(*stub_, kToken2).ok());
  const grpc::Status none = list_runs(*stub_, "");
  EXPECT_EQ(none.error_code(), grpc::StatusCode::UNAUTHENTICATED) << none.error_message();
  const grpc::Status wrong = list_runs(*stub_, "alpha-7Fq2-tokeX");
  EXPECT_EQ(wrong.error_code(), grpc::StatusCode::UNAUTHENTICATED) << wrong.error_message();
  EXPECT_EQ(list_runs(*stub_, kToken1 + "x").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(list_runs(*stub_, "").error_message().find(kToken1), std::string::npos);
  {  // A token in another scheme, or without one, is no token.
    v1::ListRunsRequest req;
    v1::ListRunsResponse resp;
    auto ctx = context();
    ctx->AddMetadata("authorization", "Basic " + kToken1);
    EXPECT_EQ(stub_->ListRuns(ctx.get(), req, &resp).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
    auto ctx2 = context();
    ctx2->AddMetadata("authorization", kToken1);
    EXPECT_EQ(stub_->ListRuns(ctx2.get(), req, &resp).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
  }
  // Streams and mutating calls are checked the same way (and do nothing without a token).
  EXPECT_EQ(watch_events_status(*stub_, "").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(watch_events_status(*stub_, kToken1).error_code(), grpc::StatusCode::NOT_FOUND);
  {
    v1::SubmitRunRequest req;
    req.set_run_id("sneaky");
    req.set_scene_toml(tiny_scene(0.1));
    v1::SubmitRunResponse resp;
    auto ctx = ctx_with("");
    EXPECT_EQ(stub_->SubmitRun(ctx.get(), req, &resp).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
    auto ctx2 = ctx_with(kToken2);
    EXPECT_TRUE(stub_->SubmitRun(ctx2.get(), req, &resp).ok());
    v1::GetRunRequest g;
    g.set_run_id("sneaky");
    v1::RunInfo info;
    auto ctx3 = ctx_with("");
    EXPECT_EQ(stub_->GetRun(ctx3.get(), g, &info).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  // Reflection is no way around the token: v1alpha's call is cancelled (by the interceptor),
  // v1's answered UNAUTHENTICATED (by its handler), as grancyl.v1's calls are.
  EXPECT_FALSE(reflection_v1alpha_status(daemon_->channel(), "").ok());
  EXPECT_TRUE(reflection_v1alpha_status(daemon_->channel(), kToken1).ok());
#if GRANCYL_OWN_REFLECTION_V1
  EXPECT_EQ(reflection_v1_status(daemon_->channel(), "").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(reflection_v1_status(daemon_->channel(), "not-a-token").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(reflection_v1_status(daemon_->channel(), kToken1).ok());
#endif

  // A plaintext client gets nowhere; nor does TLS with another CA.
  auto plain = v1::Grancyl::NewStub(
      grpc::CreateChannel(daemon_->address(), grpc::InsecureChannelCredentials()));
  const grpc::Status p = list_runs(*plain, kToken1);
  EXPECT_EQ(p.error_code(), grpc::StatusCode::UNAVAILABLE) << p.error_message();
  auto foreign = v1::Grancyl::NewStub(grpc::CreateChannel(daemon_->address(), tls(pki_.other_ca)));
  EXPECT_EQ(list_runs(*foreign, kToken1).error_code(), grpc::StatusCode::UNAVAILABLE);

  // Refusals are logged with the peer address and the reason, never with a token.
  const std::string log = daemon_->log();
  EXPECT_NE(log.find("unauthenticated call to /grancyl.v1.Grancyl/ListRuns from ipv4:127.0.0.1:"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("invalid bearer token"), std::string::npos);
  EXPECT_NE(log.find("/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo"),
            std::string::npos);
  EXPECT_EQ(log.find(kToken1), std::string::npos);
  EXPECT_EQ(log.find(kToken2), std::string::npos);
  EXPECT_EQ(log.find("alpha-7Fq2"), std::string::npos);
}

TEST_F(SecurityTest, ClientCertificatesRequired) {
  if (!pki_.ok) GTEST_SKIP() << pki_.error;
  start_daemon({"--tls-cert", pki_.server_cert.string(), "--tls-key", pki_.server_key.string(),
                "--tls-client-ca", pki_.ca.string()},
               tls(pki_.ca, pki_.client_cert, pki_.client_key));
  EXPECT_TRUE(list_runs(*stub_, "").ok());
  // Without a client certificate, or with one the CA did not sign, the handshake fails.
  auto anon = v1::Grancyl::NewStub(grpc::CreateChannel(daemon_->address(), tls(pki_.ca)));
  EXPECT_EQ(list_runs(*anon, "").error_code(), grpc::StatusCode::UNAVAILABLE);
  auto self_signed = v1::Grancyl::NewStub(grpc::CreateChannel(
      daemon_->address(), tls(pki_.ca, pki_.other_ca, tmp_.path() / "pki" / "other-ca.key")));
  EXPECT_EQ(list_runs(*self_signed, "").error_code(), grpc::StatusCode::UNAVAILABLE);
}

TEST_F(SecurityTest, TokensOverPlaintext) {
  start_daemon({"--token-file", tokens()});
  EXPECT_TRUE(serving(daemon_->channel()));
  EXPECT_EQ(list_runs(*stub_, "").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(list_runs(*stub_, "nope").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(list_runs(*stub_, kToken2).ok());
  EXPECT_FALSE(reflection_v1alpha_status(daemon_->channel(), "").ok());
  EXPECT_TRUE(reflection_v1alpha_status(daemon_->channel(), kToken2).ok());
#if GRANCYL_OWN_REFLECTION_V1
  EXPECT_EQ(reflection_v1_status(daemon_->channel(), "").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(reflection_v1_status(daemon_->channel(), kToken2).ok());
#endif
  // Many refusals in a row: logged, but rate-limited, and still never a token.
  for (int i = 0; i < 60; ++i) list_runs(*stub_, "wrong-" + std::to_string(i));
  const std::string log = daemon_->log();
  EXPECT_EQ(log.find(kToken2), std::string::npos);
  EXPECT_EQ(log.find("wrong-"), std::string::npos);
  std::size_t lines = 0;
  for (std::size_t p = 0; (p = log.find("unauthenticated call", p)) != std::string::npos; ++p)
    ++lines;
  EXPECT_LE(lines, 25u);
}

TEST_F(SecurityTest, BadAccessConfigurationStopsTheDaemon) {
  const std::string data = (tmp_.path() / "d").string();
  std::string log;
  auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"--listen", "127.0.0.1:0", "--data-dir", data};
    args.insert(args.end(), extra.begin(), extra.end());
    return grancyl::test::run_grancyld_to_exit(args, log, 30);
  };
  EXPECT_EQ(run({"--tls-cert", "x.pem"}), 2);
  EXPECT_NE(log.find("--tls-cert x.pem: needs --tls-key too"), std::string::npos) << log;
  EXPECT_EQ(run({"--tls-client-ca", "ca.pem"}), 2);
  EXPECT_EQ(run({"--token-file", (tmp_.path() / "missing").string()}), 1);
  EXPECT_NE(log.find("cannot read --token-file"), std::string::npos) << log;
  std::ofstream(tmp_.path() / "empty-tokens") << "# nothing here\n\n";
  EXPECT_EQ(run({"--token-file", (tmp_.path() / "empty-tokens").string()}), 1);
  EXPECT_NE(log.find("holds no token"), std::string::npos) << log;
  std::ofstream(tmp_.path() / "junk.pem") << "not a certificate\n";
  EXPECT_EQ(run({"--tls-cert", (tmp_.path() / "junk.pem").string(), "--tls-key",
                 (tmp_.path() / "junk.pem").string()}),
            1);
  EXPECT_EQ(run({"--tls-cert", (tmp_.path() / "nope.pem").string(), "--tls-key",
                 (tmp_.path() / "nope.pem").string()}),
            1);
  EXPECT_NE(log.find("cannot read --tls-cert"), std::string::npos) << log;
}

// Every RPC that takes a run id or an artifact name refuses names that could leave
// <data-dir>/runs/<run-id>/, and nothing outside it is ever read.
TEST_F(SecurityTest, PathTraversalThroughEveryNamedRpc) {
  start_daemon();
  submit("victim", tiny_scene(0.05), true);
  wait_for("victim", {v1::RUN_STATE_FINISHED});
  const std::string secret = "TOP-SECRET-CONTENT";
  std::ofstream(data_dir() / "secret.txt") << secret;
  std::ofstream(data_dir() / "runs" / "secret.txt") << secret;
  // A link planted inside a run directory is never followed.
  fs::create_symlink(data_dir() / "secret.txt", data_dir() / "runs" / "victim" / "link.toml");
  fs::create_directory_symlink(data_dir(), data_dir() / "runs" / "victim" / "up");

  const std::vector<std::string> bad_ids = {"..",
                                            ".",
                                            "../victim",
                                            "victim/..",
                                            "victim/../victim",
                                            "/etc",
                                            "victim/",
                                            "a\\..\\b",
                                            "%2e%2e",
                                            "VICTIM",
                                            std::string("vic\0tim", 7),
                                            std::string(65, 'a'),
                                            "v\xc3\xa9",
                                            "victim ",
                                            "",
                                            "-/.."};
  int calls = 0;
  auto expect_invalid = [&](const grpc::Status& st, const std::string& rpc, const std::string& id) {
    ++calls;
    // An empty id is refused too, and anything refused says which field.
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << rpc << " '" << id << "': " << st.error_message();
    EXPECT_EQ(st.error_message().find(secret), std::string::npos);
  };
  for (const std::string& id : bad_ids) {
    v1::RunInfo info;
    {
      v1::StartRunRequest r;
      r.set_run_id(id);
      auto c = context();
      expect_invalid(stub_->StartRun(c.get(), r, &info), "StartRun", id);
    }
    {
      v1::PauseRunRequest r;
      r.set_run_id(id);
      auto c = context();
      expect_invalid(stub_->PauseRun(c.get(), r, &info), "PauseRun", id);
    }
    {
      v1::ResumeRunRequest r;
      r.set_run_id(id);
      auto c = context();
      expect_invalid(stub_->ResumeRun(c.get(), r, &info), "ResumeRun", id);
    }
    {
      v1::CheckpointRunRequest r;
      r.set_run_id(id);
      auto c = context();
      expect_invalid(stub_->CheckpointRun(c.get(), r, &info), "CheckpointRun", id);
    }
    {
      v1::CancelRunRequest r;
      r.set_run_id(id);
      auto c = context();
      expect_invalid(stub_->CancelRun(c.get(), r, &info), "CancelRun", id);
    }
    {
      v1::SetOmegaRequest r;
      r.set_run_id(id);
      r.set_omega(0.3);
      auto c = context();
      expect_invalid(stub_->SetOmega(c.get(), r, &info), "SetOmega", id);
    }
    {
      v1::GetRunRequest r;
      r.set_run_id(id);
      auto c = context();
      expect_invalid(stub_->GetRun(c.get(), r, &info), "GetRun", id);
    }
    {
      v1::GetSamplesRequest r;
      r.set_run_id(id);
      v1::GetSamplesResponse resp;
      auto c = context();
      expect_invalid(stub_->GetSamples(c.get(), r, &resp), "GetSamples", id);
    }
    {
      v1::GetEventsRequest r;
      r.set_run_id(id);
      v1::GetEventsResponse resp;
      auto c = context();
      expect_invalid(stub_->GetEvents(c.get(), r, &resp), "GetEvents", id);
    }
    {
      v1::ListArtifactsRequest r;
      r.set_run_id(id);
      v1::ListArtifactsResponse resp;
      auto c = context();
      expect_invalid(stub_->ListArtifacts(c.get(), r, &resp), "ListArtifacts", id);
    }
    {
      v1::WatchSamplesRequest r;
      r.set_run_id(id);
      auto c = context();
      auto rd = stub_->WatchSamples(c.get(), r);
      v1::Sample s;
      EXPECT_FALSE(rd->Read(&s));
      expect_invalid(rd->Finish(), "WatchSamples", id);
    }
    {
      v1::WatchEventsRequest r;
      r.set_run_id(id);
      auto c = context();
      auto rd = stub_->WatchEvents(c.get(), r);
      v1::Event e;
      EXPECT_FALSE(rd->Read(&e));
      expect_invalid(rd->Finish(), "WatchEvents", id);
    }
    {
      v1::StreamSnapshotsRequest r;
      r.set_run_id(id);
      auto c = context();
      auto rd = stub_->StreamSnapshots(c.get(), r);
      v1::Frame f;
      EXPECT_FALSE(rd->Read(&f));
      expect_invalid(rd->Finish(), "StreamSnapshots", id);
    }
    {
      v1::FetchArtifactRequest r;
      r.set_run_id(id);
      r.set_name("scene.toml");
      auto c = context();
      auto rd = stub_->FetchArtifact(c.get(), r);
      v1::ArtifactChunk ch;
      EXPECT_FALSE(rd->Read(&ch));
      expect_invalid(rd->Finish(), "FetchArtifact", id);
    }
    if (!id.empty()) {  // SubmitRun: an empty id means "pick one", which is fine
      v1::SubmitRunResponse resp;
      expect_invalid(try_submit(id, tiny_scene(0.05), false, &resp), "SubmitRun", id);
    }
  }

  // Artifact names.
  const std::vector<std::string> bad_names = {"../secret.txt",
                                              "../../secret.txt",
                                              "/etc/passwd",
                                              "a/../../b",
                                              "",
                                              ".",
                                              "..",
                                              "./scene.toml",
                                              "checkpoints/../../secret.txt",
                                              "scene.toml/..",
                                              "checkpoints//x",
                                              "..\\secret.txt",
                                              std::string("scene.toml\0../x", 15),
                                              std::string(513, 'a'),
                                              "scene.toml ",
                                              "%2e%2e/secret.txt",
                                              "/",
                                              "//etc/passwd",
                                              "up/secret.txt/"};
  for (const std::string& name : bad_names) {
    v1::FetchArtifactRequest r;
    r.set_run_id("victim");
    r.set_name(name);
    auto c = context();
    auto rd = stub_->FetchArtifact(c.get(), r);
    v1::ArtifactChunk ch;
    std::string got;
    while (rd->Read(&ch)) got += ch.data();
    expect_invalid(rd->Finish(), "FetchArtifact name", name);
    EXPECT_EQ(got.find(secret), std::string::npos) << name;
  }
  // Links: valid names, but never followed (NOT_FOUND), and never listed.
  for (const std::string name :
       {"link.toml", "up/secret.txt", "up/runs/secret.txt", "up/registry.sqlite3"}) {
    v1::FetchArtifactRequest r;
    r.set_run_id("victim");
    r.set_name(name);
    auto c = context();
    auto rd = stub_->FetchArtifact(c.get(), r);
    v1::ArtifactChunk ch;
    std::string got;
    while (rd->Read(&ch)) got += ch.data();
    EXPECT_EQ(rd->Finish().error_code(), grpc::StatusCode::NOT_FOUND) << name;
    EXPECT_TRUE(got.empty()) << name;
  }
  {
    v1::ListArtifactsRequest r;
    r.set_run_id("victim");
    v1::ListArtifactsResponse resp;
    auto c = context();
    ASSERT_TRUE(stub_->ListArtifacts(c.get(), r, &resp).ok());
    for (const auto& a : resp.artifacts()) {
      EXPECT_NE(a.name(), "link.toml");
      EXPECT_FALSE(a.name().starts_with("up/")) << a.name();
    }
  }
  // fill.from_file, as TOML and as a structured field: only "<run-id>/<artifact>" of a run here.
  for (const std::string ref :
       {"../secret.txt", "victim/../../secret.txt", "/etc/passwd", "victim", "victim/link.toml",
        "victim/up/secret.txt", "../runs/victim/scene.toml", "victim/./scene.toml",
        "nosuchrun/scene.toml"}) {
    v1::SubmitRunRequest req;
    req.set_scene_toml(tiny_scene(0.05));
    req.mutable_scene()->mutable_fill()->set_from_file(ref);
    req.set_validate_only(true);
    v1::SubmitRunResponse resp;
    auto c = context();
    const grpc::Status st = stub_->SubmitRun(c.get(), req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << ref;
    EXPECT_NE(st.error_message().find("scene.fill.from_file"), std::string::npos)
        << st.error_message();
  }
  {  // The TOML form of from_file goes through the same check.
    const std::string toml =
        "revolutions = 0.05\n[drum]\ndiameter = 10.0\nlength = 8.0\nomega = 0.5\n"
        "[fill]\nfrom_file = \"../secret.txt\"\n";
    const grpc::Status st = try_submit("", toml, false);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
    EXPECT_NE(st.error_message().find("fill.from_file"), std::string::npos) << st.error_message();
  }
  std::cerr << calls << " refused calls with bad run ids or names\n";
  // The daemon is still fine, and nothing was created for the refused ids.
  v1::ListRunsRequest lr;
  v1::ListRunsResponse lresp;
  auto c = context();
  ASSERT_TRUE(stub_->ListRuns(c.get(), lr, &lresp).ok());
  EXPECT_EQ(lresp.runs_size(), 1);
  std::set<std::string> dirs;
  for (const auto& e : fs::directory_iterator(data_dir() / "runs"))
    dirs.insert(e.path().filename().string());
  EXPECT_EQ(dirs, (std::set<std::string>{"victim", "secret.txt"}));
}

}  // namespace
