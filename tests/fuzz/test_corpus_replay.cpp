// Replays the bad-input corpus (tests/fuzz/corpus, see make_corpus.py and docs/reliability.md)
// in CI, without libFuzzer: scene files against parse_scene; checkpoints, H5MD snapshots and
// time series, each a valid seed plus deterministic damage (truncation, flipped and zeroed
// bytes, foreign files), against their readers; scene files and SubmitRun requests through a
// real grancyld. Nothing may crash or hang, and every refusal must be the documented error.
//
// Each file reader runs in a child process with an alarm, so a crash or a hang names the input
// instead of taking the test binary down.
//
// Every input in corpus/<kind>/ must pass: the reproducers of the engine findings that were
// fixed (found-*) included. corpus/open-issues/<kind>/ holds what cannot be fixed in grancyl
// (a crash inside HDF5 1.10.8 itself, docs/reliability.md): replayed in a child, a crash there
// is reported, not failed (GRANCYL_STRICT_CORPUS=1: failed too, e.g. with a newer HDF5); a hang
// or an exception of the wrong type fails.
#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <thread>

#include "daemon_harness.hpp"
#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/io/timeseries.hpp"
#include "grancyl/scene_file.hpp"
#include "grancyl/v1/grancyl.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = grancyl::v1;
namespace io = grancyl::io;

const fs::path kCorpus = GRANCYL_FUZZ_CORPUS;

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

struct Input {
  std::string name;
  std::string bytes;
};

// A seed file and its damaged variants (deterministic: the same inputs every run).
std::vector<Input> damaged_variants(const fs::path& seed, const std::vector<fs::path>& foreign) {
  const int spread_flips = 220;
  const std::string good = read_bytes(seed);
  std::vector<Input> out;
  out.push_back({"seed", good});
  const std::size_t n = good.size();
  // Truncations: the first bytes, around the superblock, then spread over the file.
  for (std::size_t len : {0, 1, 7, 8, 16, 47, 48, 95, 96, 511, 512, 1023, 2048, 4095})
    if (len < n) out.push_back({"cut-" + std::to_string(len), good.substr(0, len)});
  for (int k = 1; k < 24; ++k)
    out.push_back({"cut-" + std::to_string(n * k / 24), good.substr(0, n * k / 24)});
  // One byte inverted: every byte of the superblock, then bytes spread by an LCG.
  std::uint64_t x = 0x9e3779b97f4a7c15ull;
  std::vector<std::size_t> offsets;
  for (std::size_t i = 0; i < std::min<std::size_t>(n, 96); ++i) offsets.push_back(i);
  for (int i = 0; i < spread_flips; ++i) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    offsets.push_back(static_cast<std::size_t>((x >> 17) % n));
  }
  for (std::size_t off : offsets) {
    std::string b = good;
    b[off] = static_cast<char>(~b[off]);
    out.push_back({"flip-" + std::to_string(off), std::move(b)});
  }
  // Small integers written over 8 bytes (lengths, counts, addresses gone wrong).
  for (int i = 0; i < 40; ++i) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    const std::size_t off = static_cast<std::size_t>((x >> 13) % (n > 8 ? n - 8 : 1));
    std::string b = good;
    const std::uint64_t v = (i % 4 == 0)   ? ~0ull
                            : (i % 4 == 1) ? 0
                            : (i % 4 == 2) ? 0x7fffffffull
                                           : (x >> 40);
    std::memcpy(b.data() + off, &v, std::min<std::size_t>(8, n - off));
    out.push_back({"word-" + std::to_string(off), std::move(b)});
  }
  // Zeroed 4 KiB blocks.
  for (int k = 0; k < 12; ++k) {
    std::string b = good;
    const std::size_t off = n * k / 12;
    std::fill(b.begin() + static_cast<std::ptrdiff_t>(off),
              b.begin() + static_cast<std::ptrdiff_t>(std::min(n, off + 4096)), '\0');
    out.push_back({"zero-" + std::to_string(off), std::move(b)});
  }
  // Not HDF5 at all; the HDF5 signature on garbage; valid files of the other kinds.
  out.push_back({"text", "this is not an HDF5 file\n"});
  std::string garbage(5000, '\0');
  for (char& c : garbage) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    c = static_cast<char>(x >> 56);
  }
  out.push_back({"garbage", garbage});
  out.push_back({"signature-then-garbage", good.substr(0, 8) + garbage});
  for (const fs::path& f : foreign)
    out.push_back({"foreign-" + f.filename().string(), read_bytes(f)});
  return out;
}

bool strict() {
  const char* v = std::getenv("GRANCYL_STRICT_CORPUS");
  return v && std::string(v) == "1";
}

// Runs `body` on `bytes` (written to a file) in a child with an alarm. Returns "" if the child
// exited 0, else what went wrong.
std::string in_child(const std::string& bytes, const fs::path& file,
                     const std::function<int(const fs::path&)>& body, int alarm_ms = 10000) {
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    itimerval t{};
    t.it_value.tv_sec = alarm_ms / 1000;
    t.it_value.tv_usec = (alarm_ms % 1000) * 1000;
    ::setitimer(ITIMER_REAL, &t, nullptr);
    int rc = 3;
    try {
      rc = body(file);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "unexpected exception: %s\n", e.what());
      rc = 4;
    } catch (...) {
      rc = 5;
    }
    std::_Exit(rc);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return {};
  if (WIFSIGNALED(status))
    return WTERMSIG(status) == SIGALRM ? "hung (no answer in " + std::to_string(alarm_ms) + " ms)"
                                       : std::string("crashed: ") + strsignal(WTERMSIG(status));
  return "exit " + std::to_string(WEXITSTATUS(status)) + " (4: an exception of the wrong type)";
}

class FileCorpus : public ::testing::Test {
 protected:
  void SetUp() override { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
  // Every input of `kind` (seed variants plus files saved from fuzzing) through `body`.
  void replay(const std::string& kind, const std::vector<std::string>& foreign_kinds,
              const std::function<int(const fs::path&)>& body) {
    std::vector<fs::path> foreign;
    for (const auto& k : foreign_kinds)
      for (const auto& f : files_in(kCorpus / k))
        if (f.filename().string().starts_with("valid-")) foreign.push_back(f);
    std::vector<Input> inputs;
    for (const fs::path& f : files_in(kCorpus / kind)) {
      if (f.filename().string().starts_with("valid-")) {
        for (auto& in : damaged_variants(f, foreign)) {
          in.name = f.filename().string() + ":" + in.name;
          inputs.push_back(std::move(in));
        }
      } else {
        inputs.push_back({f.filename().string(), read_bytes(f)});  // found by a fuzzer
      }
    }
    ASSERT_GT(inputs.size(), 100u) << "no seed in " << (kCorpus / kind);
    int found = 0;
    const fs::path file = tmp_.path() / ("input-" + kind + ".h5");
    const auto t0 = std::chrono::steady_clock::now();
    for (const Input& in : inputs) {
      // A reader answers a damaged file within milliseconds; 5 s is for a loaded machine.
      const std::string why = in_child(in.bytes, file, body, 5000);
      EXPECT_TRUE(why.empty()) << kind << " input " << in.name << " (" << in.bytes.size()
                               << " bytes): " << why;
      if (in.name.starts_with("found-")) ++found;
    }
    std::cerr << kind << ": " << inputs.size() << " inputs (" << found
              << " reproducers of fixed findings) in "
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
              << " s\n";
    // What cannot be fixed here (a crash inside HDF5): reported. A hang or a wrong exception
    // would be ours, and fails.
    for (const fs::path& f : files_in(kCorpus / "open-issues" / kind)) {
      const std::string why = in_child(read_bytes(f), file, body, 5000);
      std::cerr << kind << " open issue (HDF5) " << f.filename().string() << ": "
                << (why.empty() ? "no crash in this build (it crashes under ASan)" : why) << "\n";
      EXPECT_FALSE(why.starts_with("hung") || why.starts_with("exit"))
          << f.filename() << ": " << why;
      if (strict()) {
        EXPECT_TRUE(why.empty()) << f.filename() << ": " << why;
      }
    }
  }
  grancyl::test::TempDir tmp_;
};

TEST_F(FileCorpus, Checkpoints) {
  replay("checkpoint", {"h5md", "timeseries"}, [](const fs::path& f) {
    try {
      (void)io::read_checkpoint_info(f);
    } catch (const io::FileFormatError&) {
    } catch (const io::CheckpointMismatch&) {
    }
    try {
      (void)io::read_checkpoint_unchecked(f);
    } catch (const io::FileFormatError&) {
    } catch (const io::CheckpointMismatch&) {
    }
    try {
      (void)io::read_checkpoint_scene(f);
    } catch (const io::FileFormatError&) {
    } catch (const io::CheckpointMismatch&) {
    } catch (const grancyl::SceneError&) {
    }
    return 0;
  });
}

TEST_F(FileCorpus, Snapshots) {
  replay("h5md", {"checkpoint", "timeseries"}, [](const fs::path& f) {
    try {
      io::H5mdReader r(f);
      for (std::size_t i = 0; i < r.info().frames; ++i) (void)r.frame(i);
    } catch (const io::FileFormatError&) {
    }
    return 0;
  });
}

TEST_F(FileCorpus, TimeSeries) {
  replay("timeseries", {"checkpoint", "h5md"}, [](const fs::path& f) {
    try {
      const io::TimeSeries ts = io::read_timeseries(f);
      for (std::size_t r = 0; r < ts.rows(); ++r) (void)ts.sample(r);
    } catch (const io::FileFormatError&) {
    }
    return 0;
  });
}

// Scene files that a parser must accept although they look odd.
// (Several are refused by grancyld's own checks instead: a run too long to count, profile
// bins too fine. Omega = 0 is the scene file's own error now, range-omega-zero.toml with it.)
// (range-radial-bin-tiny.toml, radial_bin = 1e-300, was one until the scene checks bounded
// the profiles at 100000 bins: it is refused now, as the server always refused it. So are
// range-huge-revolutions.toml, more than 4e18 steps, and particles-too-dense.toml, 400 grains
// at one point, since the scene checks refuse runs the step counter cannot hold and pairs
// overlapping into a blow-up.)
const std::set<std::string> kOddButValid = {
    "syntax-bom-and-crlf.toml", "range-omega-huge.toml", "range-sample-interval-tiny.toml",
    "range-subnormal-revolutions.toml", "schema-name-huge.toml"};

TEST(SceneCorpus, EveryFileIsASceneOrASceneError) {
  int accepted = 0, refused = 0;
  for (const fs::path& f : files_in(kCorpus / "scene")) {
    const std::string name = f.filename().string();
    const std::string text = read_bytes(f);
    const auto t0 = std::chrono::steady_clock::now();
    bool ok = false;
    try {
      const grancyl::Scene s = grancyl::parse_scene(text, name);
      ok = true;
      const std::string once = grancyl::scene_to_toml(s);
      EXPECT_EQ(grancyl::scene_to_toml(grancyl::parse_scene(once, "again")), once) << name;
    } catch (const grancyl::SceneError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << name << ": " << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << name << ": not a SceneError: " << e.what();
    }
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0)
        << name;
    const bool want_ok = name.starts_with("valid-") || kOddButValid.count(name);
    if (!name.starts_with("found-") && !name.starts_with("file-")) {
      EXPECT_EQ(ok, want_ok) << name << (ok ? " was accepted" : " was refused");
    }
    (ok ? accepted : refused)++;
  }
  std::cerr << "scene corpus: " << accepted << " accepted, " << refused << " refused\n";
  EXPECT_GT(accepted + refused, 100);
}

bool valid_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const int len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (len == 0 || i + len > s.size()) return false;
    for (int k = 1; k < len; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 2) return false;
    i += static_cast<std::size_t>(len);
  }
  return true;
}

// Every scene file and request through SubmitRun of a real daemon: OK or a clean refusal,
// each within its deadline, and the daemon serves on.
TEST(RequestCorpus, ThroughTheDaemon) {
  grancyl::test::TempDir tmp;
  grancyl::test::Daemon daemon(tmp.path() / "data",
                               {"--max-particles", "20000", "--max-particle-steps", "2000000",
                                "--max-concurrent-runs", "2", "--threads-per-run", "1"});
  auto stub = v1::Grancyl::NewStub(daemon.channel());
  const std::set<grpc::StatusCode> clean = {
      grpc::StatusCode::OK, grpc::StatusCode::INVALID_ARGUMENT,
      grpc::StatusCode::RESOURCE_EXHAUSTED, grpc::StatusCode::ALREADY_EXISTS};
  std::map<int, int> codes;
  int calls = 0;
  int started = 0;
  std::map<int, int> outcomes;  // terminal states of the runs started
  auto send = [&](v1::SubmitRunRequest req, const std::string& what) {
    for (bool validate : {true, false}) {
      if (!validate && req.validate_only()) continue;
      req.set_validate_only(validate);
      req.set_start(false);
      v1::SubmitRunResponse resp;
      auto ctx = grancyl::test::context(15);
      const auto t0 = std::chrono::steady_clock::now();
      const grpc::Status st = stub->SubmitRun(ctx.get(), req, &resp);
      ++calls;
      ++codes[st.error_code()];
      // A string field that is not UTF-8 makes the request unparsable: gRPC itself refuses it
      // (INTERNAL, before any handler runs).
      const bool unparsable =
          st.error_code() == grpc::StatusCode::INTERNAL && !valid_utf8(req.scene_toml());
      EXPECT_TRUE(clean.count(st.error_code()) || unparsable)
          << what << ": " << st.error_code() << " " << st.error_message();
      EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0)
          << what;
      if (st.error_code() == grpc::StatusCode::INVALID_ARGUMENT) {
        EXPECT_FALSE(st.error_message().empty()) << what;
      }
      if (!st.ok()) return;  // refused when validated: refused when stored too
    }
    // Accepted: run the same scene for a few steps; the daemon must survive whatever it holds.
    v1::SubmitRunRequest run = req;
    run.clear_run_id();
    run.set_validate_only(false);
    run.set_start(true);
    run.mutable_scene()->set_revolutions(0.002);
    v1::SubmitRunResponse resp;
    auto ctx = grancyl::test::context(15);
    const grpc::Status st = stub->SubmitRun(ctx.get(), run, &resp);
    if (!st.ok()) {
      EXPECT_TRUE(clean.count(st.error_code())) << what << " (short run): " << st.error_message();
      return;
    }
    ++started;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    for (;;) {
      v1::GetRunRequest g;
      g.set_run_id(resp.run().run_id());
      v1::RunInfo info;
      auto c = grancyl::test::context(10);
      const grpc::Status gs = stub->GetRun(c.get(), g, &info);
      ASSERT_TRUE(gs.ok()) << what << ": the daemon stopped answering: " << gs.error_message()
                           << "\n"
                           << daemon.log();
      if (info.state() >= v1::RUN_STATE_FINISHED) {
        ++outcomes[info.state()];
        break;
      }
      ASSERT_LT(std::chrono::steady_clock::now(), give_up) << what << ": short run never ended";
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  };
  for (const fs::path& f : files_in(kCorpus / "scene")) {
    v1::SubmitRunRequest req;
    req.set_scene_toml(read_bytes(f));
    send(req, f.filename().string());
  }
  for (const fs::path& f : files_in(kCorpus / "request")) {
    v1::SubmitRunRequest req;
    ASSERT_TRUE(google::protobuf::TextFormat::ParseFromString(read_bytes(f), &req)) << f.filename();
    send(req, f.filename().string());
  }
  // Still serving, and nothing internal went wrong.
  auto health = grpc::health::v1::Health::NewStub(daemon.channel());
  grpc::health::v1::HealthCheckRequest hreq;
  grpc::health::v1::HealthCheckResponse hresp;
  auto ctx = grancyl::test::context(5);
  ASSERT_TRUE(health->Check(ctx.get(), hreq, &hresp).ok());
  EXPECT_EQ(hresp.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  const std::string log = daemon.log();
  // (Runs that fail log an error; anything else logged as an error is a finding.)
  for (std::size_t p = log.find("[error]"); p != std::string::npos;
       p = log.find("[error]", p + 1)) {
    const std::string line = log.substr(p, log.find('\n', p) - p);
    EXPECT_TRUE(line.find("failed at step") != std::string::npos ||
                line.find("cannot start") != std::string::npos)
        << line;
  }
  EXPECT_EQ(log.find("[critical]"), std::string::npos) << log;
  std::cerr << "requests: " << calls << " SubmitRun calls;";
  for (const auto& [code, n] : codes) std::cerr << " code " << code << " x" << n;
  std::cerr << "; " << started << " accepted scenes run briefly, ended:";
  for (const auto& [state, n] : outcomes)
    std::cerr << " " << v1::RunState_Name(static_cast<v1::RunState>(state)) << " x" << n;
  std::cerr << "\n";
}

}  // namespace
