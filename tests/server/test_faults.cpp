// Faults of a real grancyld: SIGKILL at random moments (while stepping, right after a
// checkpoint or snapshot was announced, with streams open) again and again, a full disk and an
// unwritable run directory. After each restart every run must resume and end in exactly the
// state of an uninterrupted run, with the same samples, valid files and an event log without
// gaps or repeats.
//
// GRANCYL_KILL_ROUNDS (default 20) and GRANCYL_KILL_SECONDS (default 60) size the kill loop;
// GRANCYL_KILL_SEED repeats a sequence of kill moments.
#include <fcntl.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/mount.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <thread>
#include <tuple>

#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/io/timeseries.hpp"
#include "grancyld_fixture.hpp"
#include "grpc/health/v1/health.grpc.pb.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = grancyl::v1;
using grancyl::test::context;
using grancyl::test::DaemonFixture;
using grancyl::test::tiny_scene;

double env_number(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atof(v) : fallback;
}

using EventKey = std::tuple<int, std::int64_t, std::string>;

// The engine events a deterministic run logs (checkpoints at intervals and at the end,
// snapshots, revolution milestones, the end), sorted. A checkpoint logged on recovery stands
// for the interval checkpoint whose event the crash lost.
std::vector<EventKey> replayable(const std::vector<v1::Event>& evs) {
  std::vector<EventKey> out;
  for (const auto& e : evs) {
    std::string m = e.message();
    switch (e.kind()) {
      case v1::EVENT_KIND_CHECKPOINT:
        if (m.ends_with(" (found on recovery)")) m = m.substr(0, m.size() - 20) + " (interval)";
        if (!m.ends_with(" (interval)") && !m.ends_with(" (finished)")) continue;
        break;
      case v1::EVENT_KIND_SNAPSHOT:
      case v1::EVENT_KIND_FINISHED:
        break;
      case v1::EVENT_KIND_MILESTONE:
        if (!m.starts_with("revolution ")) continue;
        break;
      default:
        continue;
    }
    out.emplace_back(e.kind(), e.step(), m);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string describe(const std::vector<EventKey>& v) {
  std::string s;
  for (const auto& [k, step, m] : v)
    s += "  " + v1::EventKind_Name(static_cast<v1::EventKind>(k)) + " @" + std::to_string(step) +
         " " + m + "\n";
  return s;
}

// What an uninterrupted run leaves, to compare a crashed one with.
struct Outcome {
  v1::RunInfo info;
  std::vector<v1::Sample> samples;
  std::vector<EventKey> events;
  std::vector<std::int64_t> series_steps, snapshot_steps;
  bool file_set_aside = false;  // grancyld moved a damaged snapshots.h5 / timeseries.h5 aside
};

// `got` is a start of `ref` followed by its end: what a damaged file set aside after a crash
// leaves, its frames or rows that still read copied into the new file (none if it did not
// open, all if it did) and the run's own from its restart on.
bool is_start_and_end_of(const std::vector<std::int64_t>& got,
                         const std::vector<std::int64_t>& ref) {
  if (std::adjacent_find(got.begin(), got.end(), std::greater_equal<>()) != got.end())
    return false;  // a frame or row twice, or out of order
  // The run finished, so its own frames or rows run to the end: a prefix alone (even an
  // empty one) is a file the resumed run never wrote to.
  if (ref.empty() || got.empty()) return got.empty() && ref.empty();
  if (got.back() != ref.back()) return false;
  const auto start = std::mismatch(got.begin(), got.end(), ref.begin(), ref.end()).first;
  const auto rest = static_cast<std::size_t>(got.end() - start);
  return rest <= ref.size() &&
         std::equal(start, got.end(), ref.end() - static_cast<std::ptrdiff_t>(rest));
}

class FaultTest : public DaemonFixture {
 protected:
  // grancyld with one worker and one thread per run, started through `launcher` (the
  // FailingWrites shim, whose writes fail on demand).
  void start_one_worker_daemon(const std::vector<std::string>& launcher) {
    daemon_ = std::make_unique<grancyl::test::Daemon>(
        data_dir(),
        std::vector<std::string>{"--max-concurrent-runs", "1", "--threads-per-run", "1"}, nullptr,
        launcher);
    stub_ = v1::Grancyl::NewStub(daemon_->channel());
  }

  Outcome outcome(const std::string& id) {
    Outcome o;
    o.info = get(id);
    o.samples = samples(id);
    const std::vector<v1::Event> evs = events(id);
    // seq: 1, 2, 3, ... without a gap or a repeat.
    for (std::size_t i = 0; i < evs.size(); ++i)
      EXPECT_EQ(evs[i].seq(), static_cast<std::int64_t>(i + 1)) << id;
    o.events = replayable(evs);
    // A damaged output that grancyld set aside: keep it for the engine's post-mortem.
    if (const char* keep = std::getenv("GRANCYL_FAULT_ARTIFACTS"))
      for (const char* name : {"snapshots.h5.damaged", "timeseries.h5.damaged"})
        if (std::error_code ec; fs::exists(data_dir() / "runs" / id / name, ec))
          fs::copy_file(data_dir() / "runs" / id / name, fs::path(keep) / (id + "-" + name),
                        fs::copy_options::overwrite_existing, ec);
    for (const auto& e : evs)
      if (e.kind() == v1::EVENT_KIND_WARNING && e.message().find(".damaged") != std::string::npos)
        o.file_set_aside = true;
    const fs::path dir = data_dir() / "runs" / id;
    // A kill between the move and its warning event leaves the moved file as the only trace.
    for (const char* name : {"snapshots.h5.damaged", "timeseries.h5.damaged"})
      if (std::error_code ec; fs::exists(dir / name, ec)) o.file_set_aside = true;
    try {
      const auto ts = grancyl::io::read_timeseries(dir / "timeseries.h5");
      o.series_steps.assign(ts.step.begin(), ts.step.end());
    } catch (const std::exception& e) {
      ADD_FAILURE() << id << ": timeseries.h5 unreadable: " << e.what();
    }
    if (fs::exists(dir / "snapshots.h5")) {
      try {
        grancyl::io::H5mdReader r(dir / "snapshots.h5");
        for (std::size_t i = 0; i < r.info().frames; ++i)
          o.snapshot_steps.push_back(r.frame(i).step);
      } catch (const std::exception& e) {
        ADD_FAILURE() << id << ": snapshots.h5 unreadable: " << e.what();
      }
    }
    for (const auto& f : fs::directory_iterator(dir / "checkpoints")) {
      if (f.path().extension() != ".h5") continue;
      try {
        grancyl::io::read_checkpoint_info(f.path());
      } catch (const std::exception& e) {
        ADD_FAILURE() << id << ": " << f.path().filename() << " unreadable: " << e.what();
      }
    }
    return o;
  }

  void expect_same(const Outcome& got, const Outcome& ref, const std::string& id) {
    EXPECT_EQ(got.info.state(), v1::RUN_STATE_FINISHED) << id << ": " << got.info.last_error();
    EXPECT_EQ(got.info.step(), ref.info.step()) << id;
    EXPECT_EQ(got.info.final_state_digest(), ref.info.final_state_digest()) << id;
    ASSERT_EQ(got.samples.size(), ref.samples.size()) << id;
    for (std::size_t i = 0; i < got.samples.size(); ++i) {
      EXPECT_EQ(got.samples[i].step(), ref.samples[i].step()) << id << " sample " << i;
      EXPECT_EQ(got.samples[i].s_a(), ref.samples[i].s_a()) << id << " sample " << i;
      EXPECT_EQ(got.samples[i].s_r(), ref.samples[i].s_r()) << id << " sample " << i;
      EXPECT_EQ(got.samples[i].kinetic_energy(), ref.samples[i].kinetic_energy())
          << id << " sample " << i;
    }
    EXPECT_EQ(got.events, ref.events)
        << id << ": engine events differ from the uninterrupted run\n got:\n"
        << describe(got.events) << " want:\n"
        << describe(ref.events);
    if (got.file_set_aside) {
      EXPECT_TRUE(is_start_and_end_of(got.series_steps, ref.series_steps))
          << id << ": timeseries.h5 rows";
      EXPECT_TRUE(is_start_and_end_of(got.snapshot_steps, ref.snapshot_steps))
          << id << ": snapshots.h5 frames";
    } else {
      EXPECT_EQ(got.series_steps, ref.series_steps) << id << ": timeseries.h5 rows";
      EXPECT_EQ(got.snapshot_steps, ref.snapshot_steps) << id << ": snapshots.h5 frames";
    }
  }
};

// Readers that keep streams open on a run until the daemon dies.
class Watchers {
 public:
  Watchers(std::shared_ptr<grpc::Channel> ch, const std::string& id) {
    auto start = [&](auto body) {
      auto ctx = std::make_shared<grpc::ClientContext>();
      ctxs_.push_back(ctx);
      threads_.emplace_back(
          [this, ch, id, ctx, body] { body(*v1::Grancyl::NewStub(ch), ctx.get(), id); });
    };
    start([this](v1::Grancyl::Stub& s, grpc::ClientContext* ctx, const std::string& id) {
      v1::WatchSamplesRequest req;
      req.set_run_id(id);
      req.set_since_step(-1);
      auto r = s.WatchSamples(ctx, req);
      v1::Sample m;
      while (r->Read(&m)) ++messages;
      r->Finish();
    });
    start([this](v1::Grancyl::Stub& s, grpc::ClientContext* ctx, const std::string& id) {
      v1::StreamSnapshotsRequest req;
      req.set_run_id(id);
      req.set_fraction(0.3);
      req.set_max_frames_per_second(60);
      auto r = s.StreamSnapshots(ctx, req);
      v1::Frame m;
      while (r->Read(&m)) ++messages;
      r->Finish();
    });
    start([this](v1::Grancyl::Stub& s, grpc::ClientContext* ctx, const std::string& id) {
      v1::WatchEventsRequest req;
      req.set_run_id(id);
      auto r = s.WatchEvents(ctx, req);
      v1::Event m;
      while (r->Read(&m)) ++messages;
      r->Finish();
    });
  }
  ~Watchers() {
    for (auto& c : ctxs_) c->TryCancel();
    for (auto& t : threads_) t.join();
  }
  std::atomic<long> messages{0};

 private:
  std::vector<std::shared_ptr<grpc::ClientContext>> ctxs_;
  std::vector<std::thread> threads_;
};

TEST_F(FaultTest, RandomKillsResumeExactly) {
  const int target = static_cast<int>(env_number("GRANCYL_KILL_ROUNDS", 20));
  const double budget = env_number("GRANCYL_KILL_SECONDS", 60);
  const unsigned seed =
      static_cast<unsigned>(env_number("GRANCYL_KILL_SEED", std::random_device{}()));
  std::mt19937 rng(seed);
  std::cerr << "kill seed " << seed << " (GRANCYL_KILL_SEED repeats it)\n";
  const std::vector<std::string> args = {"--max-concurrent-runs", "1", "--threads-per-run", "1"};
  // Checkpoints every 0.05 revolutions (about 125 steps), a snapshot every other sample.
  const std::string scene = tiny_scene(2.0, 0.05, 2, "kill", 0.025);

  start_daemon(args);
  submit("reference", scene, true);
  ASSERT_EQ(wait_for("reference", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED}).state(),
            v1::RUN_STATE_FINISHED);
  const Outcome ref = outcome("reference");
  ASSERT_FALSE(ref.events.empty());

  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<std::string> in_flight;
  int next = 0, kills = 0, in_checkpoint_write = 0, verified = 0, set_aside = 0;
  long streamed = 0;
  std::map<int, int> modes;
  auto top_up = [&] {
    while (in_flight.size() < 2) {
      const std::string id = "kill-" + std::to_string(next++);
      submit(id, scene, true);
      in_flight.push_back(id);
    }
  };
  auto collect_finished = [&] {
    for (auto it = in_flight.begin(); it != in_flight.end();) {
      const v1::RunInfo info = get(*it);
      if (info.state() == v1::RUN_STATE_FAILED) {
        ADD_FAILURE() << *it << " failed: " << info.last_error();
        if (const char* keep = std::getenv("GRANCYL_FAULT_ARTIFACTS")) {  // for a post-mortem
          std::error_code ec;
          fs::copy(data_dir() / "runs" / *it, fs::path(keep) / *it, fs::copy_options::recursive,
                   ec);
        }
        it = in_flight.erase(it);
      } else if (info.state() == v1::RUN_STATE_FINISHED) {
        const Outcome got = outcome(*it);
        expect_same(got, ref, *it);
        set_aside += got.file_set_aside;
        ++verified;
        it = in_flight.erase(it);
      } else {
        ++it;
      }
    }
  };
  // The daemon stops restarting a run that it found running at the same step five times in a
  // row (a crash loop; RunManager::kMaxFruitlessRestarts). On a loaded machine kills can come
  // faster than a resumed run takes its first sample, and that guard would pause the run, not
  // the daemon's recovery fail. So after two such restarts the next kill waits for a sample
  // past the step the run was resumed at.
  auto wait_for_progress_if_stalled = [&](const std::string& id) {
    std::int64_t at = -1;
    int stalled = 0;
    const std::vector<v1::Event> log = events(id);
    for (auto e = log.rbegin(); e != log.rend(); ++e) {
      if (e->kind() != v1::EVENT_KIND_RECOVERED) continue;
      if (e->message().find("while the run was running") == std::string::npos) break;
      if (at >= 0 && e->step() != at) break;
      at = e->step();
      ++stalled;
    }
    if (stalled < 2) return;
    for (int i = 0; i < 12000; ++i) {  // a minute at most
      const std::vector<v1::Sample> got = samples(id);
      if (!got.empty() && got.back().step() > at) return;
      const v1::RunState state = get(id).state();
      if (state != v1::RUN_STATE_RUNNING && state != v1::RUN_STATE_QUEUED) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  };
  top_up();
  while (kills < target && elapsed() < budget && !HasFatalFailure()) {
    std::string running;
    for (int i = 0; i < 200 && running.empty(); ++i) {
      for (const auto& id : in_flight)
        if (get(id).state() == v1::RUN_STATE_RUNNING) running = id;
      if (running.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (running.empty()) {  // both finished meanwhile
      collect_finished();
      top_up();
      continue;
    }
    wait_for_progress_if_stalled(running);
    {
      Watchers watchers(daemon_->channel(), running);
      const int mode = static_cast<int>(rng() % 3);
      ++modes[mode];
      if (mode == 0) {
        // Any moment: mostly stepping, sometimes a checkpoint or sample write.
        std::this_thread::sleep_for(std::chrono::milliseconds(5 + rng() % 250));
      } else {
        // Aimed at a checkpoint (mode 1) or snapshot (mode 2) write: time two announcements
        // of that kind, then kill a little before the next one is due, while it is written.
        const v1::EventKind want = mode == 1 ? v1::EVENT_KIND_CHECKPOINT : v1::EVENT_KIND_SNAPSHOT;
        v1::WatchEventsRequest req;
        req.set_run_id(running);
        req.set_after_seq(get(running).last_event_seq());
        auto ctx = context(3);
        auto reader = stub_->WatchEvents(ctx.get(), req);
        v1::Event e;
        std::vector<std::chrono::steady_clock::time_point> seen;
        while (seen.size() < 2 && reader->Read(&e))
          if (e.kind() == want) seen.push_back(std::chrono::steady_clock::now());
        if (seen.size() == 2) {
          const auto period = seen[1] - seen[0];
          const auto early = std::chrono::microseconds(rng() % 4000);
          std::this_thread::sleep_until(
              seen[1] + period - std::min<std::chrono::steady_clock::duration>(early, period));
        }
        daemon_->kill9();
        ctx->TryCancel();
        reader->Finish();
      }
      daemon_->kill9();
      ++kills;
      streamed += watchers.messages;
    }
    for (const auto& id : in_flight) {
      std::error_code ec;
      for (const auto& f : fs::directory_iterator(data_dir() / "runs" / id / "checkpoints", ec))
        if (f.path().extension() == ".tmp") {
          ++in_checkpoint_write;
          break;
        }
    }
    start_daemon(args);
    collect_finished();
    top_up();
  }
  // The runs still going finish by themselves.
  for (const auto& id : in_flight) {
    const v1::RunInfo info = wait_for(id, {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED}, 60);
    if (info.state() != v1::RUN_STATE_FINISHED) {
      for (const auto& e : events(id))
        if (e.kind() == v1::EVENT_KIND_ERROR || e.kind() == v1::EVENT_KIND_WARNING ||
            e.kind() == v1::EVENT_KIND_PAUSED)
          std::cerr << id << " event " << e.seq() << " " << v1::EventKind_Name(e.kind()) << " @"
                    << e.step() << ": " << e.message() << "\n";
      if (const char* keep = std::getenv("GRANCYL_FAULT_ARTIFACTS")) {
        std::error_code ec;
        fs::copy(data_dir() / "runs" / id, fs::path(keep) / id, fs::copy_options::recursive, ec);
      }
    }
  }
  collect_finished();
  EXPECT_TRUE(in_flight.empty());
  std::cerr << "kills: " << kills << " (any moment " << modes[0] << ", aimed at a checkpoint write "
            << modes[1] << ", at a snapshot write " << modes[2] << "); " << in_checkpoint_write
            << " left a checkpoint half-written; " << verified
            << " runs verified against the reference; " << streamed << " stream messages read; "
            << set_aside << " runs had a damaged output file set aside; " << elapsed() << " s\n";
  EXPECT_GE(kills, std::min(target, 10));
  EXPECT_GE(verified, 1);
}

// ---------------------------------------------------------------- disk full, unwritable

// Mounts a small tmpfs (root only); unmounted on destruction.
class Tmpfs {
 public:
  Tmpfs(const fs::path& at, const std::string& size) : at_(at) {
    fs::create_directories(at);
    mounted_ = ::geteuid() == 0 && ::mount("tmpfs", at.c_str(), "tmpfs", 0,
                                           ("size=" + size + ",mode=0755").c_str()) == 0;
  }
  ~Tmpfs() {
    if (mounted_) ::umount2(at_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }

 private:
  fs::path at_;
  bool mounted_ = false;
};

// Fills the file system holding `dir` until a write fails; returns the filler's path.
fs::path fill_up(const fs::path& dir) {
  const fs::path filler = dir / "filler.bin";
  std::ofstream out(filler, std::ios::binary);
  const std::string block(1 << 16, 'x');
  for (int i = 0; i < 1 << 14 && out; ++i) out.write(block.data(), block.size()), out.flush();
  // A few small writes take the last partial block.
  for (int i = 0; i < 64 && out; ++i) out.write(block.data(), 512), out.flush();
  return filler;
}

bool has_event(const std::vector<v1::Event>& evs, v1::EventKind kind, const std::string& text) {
  for (const auto& e : evs)
    if (e.kind() == kind && e.message().find(text) != std::string::npos) return true;
  return false;
}

TEST_F(FaultTest, DiskFullPausesAndResumes) {
  Tmpfs runs(data_dir() / "runs", "24m");
  if (!runs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs (needs root)";
  start_daemon();
  const std::string scene = tiny_scene(8.0, 0.1, 1, "full", 0.05);
  submit("reference", scene, true);
  ASSERT_EQ(wait_for("reference", {v1::RUN_STATE_FINISHED}).state(), v1::RUN_STATE_FINISHED);
  const Outcome ref = outcome("reference");

  submit("full", scene, true);
  for (int i = 0; i < 1000 && get("full").latest_checkpoint().empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const fs::path filler = fill_up(data_dir() / "runs");
  const v1::RunInfo paused =
      wait_for("full", {v1::RUN_STATE_PAUSED, v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED}, 60);
  ASSERT_EQ(paused.state(), v1::RUN_STATE_PAUSED) << paused.last_error();
  // The engine's free-space guard ("disk full: N bytes free") or the failed write itself.
  const std::string& why = paused.last_error();
  EXPECT_TRUE(why.find("disk full") != std::string::npos ||
              why.find("No space left") != std::string::npos)
      << why;
  const std::vector<v1::Event> evs = events("full");
  EXPECT_TRUE(has_event(evs, v1::EVENT_KIND_ERROR, "write failed, run paused"))
      << describe(replayable(evs));
  // The daemon goes on serving.
  EXPECT_EQ(get("reference").state(), v1::RUN_STATE_FINISHED);
  // Room again: the run continues from memory and ends as the uninterrupted one did.
  fs::remove(filler);
  v1::ResumeRunRequest req;
  req.set_run_id("full");
  v1::RunInfo info;
  auto ctx = context();
  ASSERT_TRUE(stub_->ResumeRun(ctx.get(), req, &info).ok());
  const v1::RunInfo done =
      wait_for("full", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED, v1::RUN_STATE_PAUSED});
  ASSERT_EQ(done.state(), v1::RUN_STATE_FINISHED) << done.last_error();
  EXPECT_EQ(done.final_state_digest(), ref.info.final_state_digest());
  EXPECT_EQ(done.step(), ref.info.step());
  const Outcome got = outcome("full");  // every file still reads
  // The write that failed is missing from the outputs (documented); nothing else is.
  EXPECT_LE(got.samples.size(), ref.samples.size());
  EXPECT_GE(got.samples.size() + 2, ref.samples.size());
  // And after a restart it is all still there.
  daemon_->kill9();
  start_daemon();
  EXPECT_EQ(get("full").final_state_digest(), ref.info.final_state_digest());
}

TEST_F(FaultTest, UnwritableRunDirectoryPauses) {
  // Root ignores permission bits; run the daemon without CAP_DAC_OVERRIDE then.
  const bool root = ::geteuid() == 0;
  if (root &&
      std::system("setpriv --bounding-set=-dac_override,-dac_read_search true >/dev/null 2>&1") !=
          0)
    GTEST_SKIP() << "running as root and setpriv cannot drop CAP_DAC_OVERRIDE";
  auto start = [&] {
    daemon_.reset();
    std::vector<std::string> launcher;
    if (root) launcher = {"setpriv", "--bounding-set=-dac_override,-dac_read_search", "--"};
    daemon_ = std::make_unique<grancyl::test::Daemon>(
        data_dir(),
        std::vector<std::string>{"--max-concurrent-runs", "1", "--threads-per-run", "1"}, nullptr,
        launcher);
    stub_ = v1::Grancyl::NewStub(daemon_->channel());
  };
  start();
  const std::string scene = tiny_scene(8.0, 0.1, 0, "ro", 0.05);
  submit("reference", scene, true);
  ASSERT_EQ(wait_for("reference", {v1::RUN_STATE_FINISHED}).state(), v1::RUN_STATE_FINISHED);
  const std::string ref_digest = get("reference").final_state_digest();

  submit("ro", scene, true);
  for (int i = 0; i < 1000 && get("ro").latest_checkpoint().empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const fs::path ckpts = data_dir() / "runs" / "ro" / "checkpoints";
  fs::permissions(ckpts, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                             fs::perms::group_exec | fs::perms::others_read |
                             fs::perms::others_exec);
  const v1::RunInfo paused =
      wait_for("ro", {v1::RUN_STATE_PAUSED, v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED}, 60);
  fs::permissions(ckpts, fs::perms::owner_all, fs::perm_options::add);
  ASSERT_EQ(paused.state(), v1::RUN_STATE_PAUSED) << paused.last_error();
  EXPECT_NE(paused.last_error().find("ermission denied"), std::string::npos) << paused.last_error();
  EXPECT_TRUE(has_event(events("ro"), v1::EVENT_KIND_ERROR, "write failed, run paused"));
  v1::ResumeRunRequest req;
  req.set_run_id("ro");
  v1::RunInfo info;
  auto ctx = context();
  ASSERT_TRUE(stub_->ResumeRun(ctx.get(), req, &info).ok());
  const v1::RunInfo done =
      wait_for("ro", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED, v1::RUN_STATE_PAUSED});
  ASSERT_EQ(done.state(), v1::RUN_STATE_FINISHED) << done.last_error();
  EXPECT_EQ(done.final_state_digest(), ref_digest);
  outcome("ro");  // every file still reads
}

// Writes to one output file fail on demand (tests/server/fail_writes.c, preloaded into
// grancyld): the next write to <suffix> fails with `err`, as one to a damaged file (EINVAL) or
// to a full disk (ENOSPC) would.
class FailingWrites {
 public:
  explicit FailingWrites(fs::path control) : control_(std::move(control)) {}
  std::vector<std::string> launcher() const {
    return {"env", std::string("LD_PRELOAD=") + GRANCYL_FAIL_WRITES_SHIM,
            "GRANCYL_FAIL_WRITES=" + control_.string()};
  }
  void fail_next(int err, const std::string& suffix) {
    const fs::path tmp = control_.string() + ".tmp";
    std::ofstream(tmp) << err << " 1 " << suffix << "\n";
    fs::rename(tmp, control_);
  }
  // Every write to <suffix> fails, each after `delay_ms`, until disarm().
  void fail_every(int err, const std::string& suffix, int delay_ms) {
    const fs::path tmp = control_.string() + ".tmp";
    std::ofstream(tmp) << err << " -1 " << suffix << " " << delay_ms << "\n";
    fs::rename(tmp, control_);
  }
  void disarm() { fs::remove(control_); }
  bool armed() const { return fs::exists(control_); }

 private:
  fs::path control_;
};

int count_events(const std::vector<v1::Event>& evs, v1::EventKind kind, const std::string& text) {
  int n = 0;
  for (const auto& e : evs)
    if (e.kind() == kind && e.message().find(text) != std::string::npos) ++n;
  return n;
}

// A steer that arrives while the driver is being built, when the build then fails (a full
// disk: the run pauses): it is in the run's Omega already. Once it was also kept for the next
// driver, which applied it after a later steer and turned the drum back to the older Omega.
TEST_F(FaultTest, ASteerDuringAFailedStartIsNotAppliedLater) {
  FailingWrites fail(tmp_.path() / "fail-writes");
  start_one_worker_daemon(fail.launcher());
  // The time series is created while the driver is built: each write to it fails after 1.5 s.
  fail.fail_every(ENOSPC, "/runs/slow/timeseries.h5", 1500);
  submit("slow", tiny_scene(0.2, 1.0), true);  // Omega 0.5 in the scene
  for (int i = 0; i < 400 && get("slow").state() != v1::RUN_STATE_RUNNING; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto steer = [&](double omega) {
    v1::SetOmegaRequest req;
    req.set_run_id("slow");
    req.set_omega(omega);
    v1::RunInfo info;
    auto ctx = context();
    const grpc::Status st = stub_->SetOmega(ctx.get(), req, &info);
    ASSERT_TRUE(st.ok()) << st.error_message();
  };
  steer(0.7);  // while the driver is being built
  {            // A checkpoint asked for now is never written: the wait ends ABORTED, not OK.
    v1::CheckpointRunRequest req;
    req.set_run_id("slow");
    req.set_wait(true);
    v1::RunInfo info;
    auto ctx = context(60);
    const grpc::Status st = stub_->CheckpointRun(ctx.get(), req, &info);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::ABORTED) << st.error_message();
    EXPECT_NE(st.error_message().find("No space left"), std::string::npos) << st.error_message();
  }
  const v1::RunInfo paused =
      wait_for("slow", {v1::RUN_STATE_PAUSED, v1::RUN_STATE_FAILED, v1::RUN_STATE_FINISHED}, 60);
  ASSERT_EQ(paused.state(), v1::RUN_STATE_PAUSED) << paused.last_error();
  ASSERT_TRUE(has_event(events("slow"), v1::EVENT_KIND_ERROR, "cannot start"))
      << describe(replayable(events("slow")));
  fail.disarm();
  steer(0.9);
  resume("slow");
  const v1::RunInfo done =
      wait_for("slow", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED, v1::RUN_STATE_PAUSED}, 60);
  ASSERT_EQ(done.state(), v1::RUN_STATE_FINISHED) << done.last_error();
  // 0.2 revolutions at Omega = 0.9, dt = 0.005: 2 pi 0.2 / (0.9 dt) = 279.3, so 280 steps
  // (0.7 would take 360).
  EXPECT_EQ(done.step(), 280);
  EXPECT_EQ(done.omega(), 0.9);
  for (const auto& e : events("slow"))
    EXPECT_FALSE(e.message().starts_with("omega changed")) << e.message();
}

// A write error of the file's own (not space, not permissions) in snapshots.h5 or
// timeseries.h5: grancyld sets the file aside and the run goes on from its newest checkpoint
// by itself, at most three times per daemon start; a full disk pauses the run instead and
// leaves the file alone.
TEST_F(FaultTest, DamagedOutputIsSetAsideAndTheRunGoesOn) {
  FailingWrites fail(tmp_.path() / "fail-writes");
  start_one_worker_daemon(fail.launcher());
  const std::string scene = tiny_scene(6.0, 0.1, 1, "dmg", 0.05);
  submit("reference", scene, true);
  ASSERT_EQ(wait_for("reference", {v1::RUN_STATE_FINISHED}).state(), v1::RUN_STATE_FINISHED);
  const Outcome ref = outcome("reference");
  ASSERT_FALSE(ref.snapshot_steps.empty());

  // Arms one failing write once the run has a checkpoint beyond `after`; waits until the write
  // has failed. Returns the checkpoint the run had.
  auto fail_once = [&](const std::string& id, int err, const std::string& file,
                       const std::string& after) {
    std::string ckpt;
    for (int i = 0; i < 2000; ++i) {
      const v1::RunInfo info = get(id);
      ckpt = info.latest_checkpoint();
      if (info.state() == v1::RUN_STATE_RUNNING && !ckpt.empty() && ckpt != after) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    fail.fail_next(err, "/runs/" + id + "/" + file);
    for (int i = 0; i < 2000 && fail.armed(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    EXPECT_FALSE(fail.armed()) << id << ": no write to " << file << " was attempted";
    return ckpt;
  };

  // 1. A damaged snapshots.h5, then a damaged timeseries.h5: set aside, the run finishes by
  //    itself with the uninterrupted run's state.
  submit("dmg", scene, true);
  const std::string first = fail_once("dmg", EINVAL, "snapshots.h5", "");
  fail_once("dmg", EINVAL, "timeseries.h5", first);
  v1::RunInfo done =
      wait_for("dmg", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED, v1::RUN_STATE_PAUSED});
  ASSERT_EQ(done.state(), v1::RUN_STATE_FINISHED) << done.last_error();
  std::vector<v1::Event> evs = events("dmg");
  EXPECT_EQ(count_events(evs, v1::EVENT_KIND_ERROR, "write failed, run paused"), 2)
      << describe(replayable(evs));
  EXPECT_TRUE(has_event(evs, v1::EVENT_KIND_WARNING, "snapshots.h5 is damaged"))
      << describe(replayable(evs));
  EXPECT_TRUE(has_event(evs, v1::EVENT_KIND_WARNING, "timeseries.h5 is damaged"))
      << describe(replayable(evs));
  EXPECT_FALSE(has_event(evs, v1::EVENT_KIND_WARNING, "paused by a failed write"));
  EXPECT_TRUE(fs::exists(data_dir() / "runs" / "dmg" / "snapshots.h5.damaged"));
  EXPECT_TRUE(fs::exists(data_dir() / "runs" / "dmg" / "timeseries.h5.damaged"));
  Outcome got = outcome("dmg");
  EXPECT_TRUE(got.file_set_aside);
  expect_same(got, ref, "dmg");
  // Nothing lost: a failed write leaves the earlier frames and rows readable, and they were
  // copied into the new files, so these hold all of the uninterrupted run's.
  // ("its 3 frames copied", "its 1 frame copied" or "the first 2 of 3 copied", by timing.)
  EXPECT_TRUE(has_event(evs, v1::EVENT_KIND_WARNING, "copied into a new snapshots.h5"))
      << describe(replayable(evs));
  EXPECT_TRUE(has_event(evs, v1::EVENT_KIND_WARNING, "copied into a new timeseries.h5"))
      << describe(replayable(evs));
  EXPECT_EQ(got.snapshot_steps, ref.snapshot_steps);
  EXPECT_EQ(got.series_steps, ref.series_steps);

  // 2. A full disk is not damage: paused, the file stays where it is; ResumeRun finishes it.
  submit("full", scene, true);
  fail_once("full", ENOSPC, "snapshots.h5", "");
  v1::RunInfo paused =
      wait_for("full", {v1::RUN_STATE_PAUSED, v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED}, 60);
  ASSERT_EQ(paused.state(), v1::RUN_STATE_PAUSED) << paused.last_error();
  EXPECT_NE(paused.last_error().find("No space left on device"), std::string::npos)
      << paused.last_error();
  EXPECT_NE(paused.last_error().find("snapshots.h5"), std::string::npos) << paused.last_error();
  EXPECT_FALSE(fs::exists(data_dir() / "runs" / "full" / "snapshots.h5.damaged"));
  evs = events("full");
  EXPECT_TRUE(has_event(evs, v1::EVENT_KIND_WARNING, "paused by a failed write"))
      << describe(replayable(evs));
  EXPECT_EQ(count_events(evs, v1::EVENT_KIND_WARNING, "is damaged"), 0);
  resume("full");
  done = wait_for("full", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED, v1::RUN_STATE_PAUSED});
  ASSERT_EQ(done.state(), v1::RUN_STATE_FINISHED) << done.last_error();
  EXPECT_EQ(done.final_state_digest(), ref.info.final_state_digest());
  EXPECT_EQ(done.last_error(), "");  // the full disk is the event log's now, not the run's state

  // 3. Three set-asides per daemon start and run: the fourth damaged write pauses the run.
  submit("again", scene, true);
  std::string last;
  for (int k = 0; k < 4; ++k) {
    last = fail_once("again", EINVAL, "snapshots.h5", last);
    if (k < 3) {
      // Requeued and running again (or already through) before the next one is armed.
      for (int i = 0;
           i < 2000 && count_events(events("again"), v1::EVENT_KIND_WARNING, "is damaged") <= k;
           ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  paused =
      wait_for("again", {v1::RUN_STATE_PAUSED, v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED}, 60);
  ASSERT_EQ(paused.state(), v1::RUN_STATE_PAUSED) << paused.last_error();
  EXPECT_NE(paused.last_error().find("snapshots.h5"), std::string::npos) << paused.last_error();
  evs = events("again");
  EXPECT_EQ(count_events(evs, v1::EVENT_KIND_WARNING, "snapshots.h5 is damaged"), 3)
      << describe(replayable(evs));
  EXPECT_TRUE(has_event(evs, v1::EVENT_KIND_WARNING, "paused by a failed write"));
  resume("again");
  done = wait_for("again", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED, v1::RUN_STATE_PAUSED});
  ASSERT_EQ(done.state(), v1::RUN_STATE_FINISHED) << done.last_error();
  EXPECT_EQ(done.final_state_digest(), ref.info.final_state_digest());
  outcome("again");  // every file still reads

  // The daemon stops cleanly after all that (HDF5 saw writes fail).
  EXPECT_EQ(daemon_->terminate(), 0) << daemon_->log();
}

// A run whose output a failed write damaged waits in the queue to be resumed (another run has
// the only worker) and is cancelled there: no worker builds its driver again, so CancelRun
// sets the file aside and copies what still reads of it, then cancels the run. Before, the
// cancelled run kept the damaged file at its name.
TEST_F(FaultTest, ACancelledRunsDamagedOutputIsSalvaged) {
  FailingWrites fail(tmp_.path() / "fail-writes");
  start_one_worker_daemon(fail.launcher());
  submit("dmg", tiny_scene(50.0, 0.1, 1, "dmg", 0.05), true);
  for (int i = 0; i < 2000 && (get("dmg").state() != v1::RUN_STATE_RUNNING ||
                               get("dmg").latest_checkpoint().empty());
       ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_FALSE(get("dmg").latest_checkpoint().empty());
  submit("blocker", tiny_scene(50.0), true);  // queued behind dmg
  fail.fail_next(EINVAL, "/runs/dmg/snapshots.h5");
  // dmg's write fails, it goes back to the queue behind blocker, which takes the worker.
  wait_for("blocker", {v1::RUN_STATE_RUNNING, v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  ASSERT_EQ(get("dmg").state(), v1::RUN_STATE_QUEUED) << describe(replayable(events("dmg")));
  EXPECT_EQ(count_events(events("dmg"), v1::EVENT_KIND_WARNING, "is damaged"), 0);
  const fs::path dir = data_dir() / "runs" / "dmg";
  EXPECT_FALSE(fs::exists(dir / "snapshots.h5.damaged"));

  v1::CancelRunRequest req;
  req.set_run_id("dmg");
  v1::RunInfo info;
  auto ctx = context(60);
  const grpc::Status st = stub_->CancelRun(ctx.get(), req, &info);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(info.state(), v1::RUN_STATE_CANCELLED);
  const std::vector<v1::Event> evs = events("dmg");
  std::string all;  // every event, warnings included (replayable() leaves them out)
  for (const auto& ev : evs)
    all += "  " + v1::EventKind_Name(ev.kind()) + " " + ev.message() + "\n";
  EXPECT_TRUE(has_event(evs, v1::EVENT_KIND_WARNING, "snapshots.h5 is damaged")) << all;
  // The warning comes before the CANCELLED event that ends a watch of the run, which is last.
  ASSERT_FALSE(evs.empty());
  EXPECT_EQ(evs.back().kind(), v1::EVENT_KIND_CANCELLED) << all;
  ASSERT_GE(evs.size(), 2u);
  EXPECT_EQ(evs[evs.size() - 2].kind(), v1::EVENT_KIND_WARNING) << all;
  EXPECT_NE(evs[evs.size() - 2].message().find("the run was cancelled"), std::string::npos) << all;
  EXPECT_TRUE(fs::exists(dir / "snapshots.h5.damaged"));
  // The copy at the run's name reads, and holds the frames written before the failed one:
  // one per sample (snapshot_every = 1), steps increasing.
  const Outcome got = outcome("dmg");
  EXPECT_FALSE(got.snapshot_steps.empty());
  EXPECT_TRUE(std::is_sorted(got.snapshot_steps.begin(), got.snapshot_steps.end()));
  ASSERT_FALSE(got.series_steps.empty());
  EXPECT_LE(got.snapshot_steps.back(), got.series_steps.back());

  v1::CancelRunRequest other;
  other.set_run_id("blocker");
  auto ctx2 = context(60);
  EXPECT_TRUE(stub_->CancelRun(ctx2.get(), other, &info).ok());
  EXPECT_EQ(daemon_->terminate(), 0) << daemon_->log();
}

TEST_F(FaultTest, ADaemonThatCannotListenLeavesItsRunsAlone) {
  // A daemon killed with a run running, then started again on a port another program holds
  // (systemd restarting it every few seconds): each failed start once resumed the run,
  // checkpointed and interrupted it, and logged six events, before it exited.
  start_daemon();
  submit("held", tiny_scene(50.0, 0.05), true);
  const fs::path ckpts = data_dir() / "runs" / "held" / "checkpoints";
  const auto ckpt_count = [&] {
    std::error_code ec;
    int n = 0;
    for (const auto& f : fs::directory_iterator(ckpts, ec))
      n += f.path().extension() == ".h5" ? 1 : 0;
    return n;
  };
  for (int i = 0; i < 1000 && ckpt_count() < 2; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GE(ckpt_count(), 2);
  daemon_->kill9();
  const int kept = ckpt_count();
  grancyl::test::TempDir other_dir;
  grancyl::test::Daemon other(other_dir.path() / "data", {"--threads-per-run", "1"});
  std::string log;
  for (int attempt = 0; attempt < 3; ++attempt) {
    EXPECT_EQ(grancyl::test::run_grancyld_to_exit(
                  {"--listen", other.address(), "--data-dir", data_dir().string()}, log),
              1);
    EXPECT_NE(log.find("cannot listen on"), std::string::npos) << log;
  }
  EXPECT_EQ(ckpt_count(), kept) << "a daemon that could not listen wrote checkpoints";
  start_daemon();
  const auto evs = events("held");
  int recovered = 0;
  for (const auto& e : evs) recovered += e.kind() == v1::EVENT_KIND_RECOVERED ? 1 : 0;
  EXPECT_EQ(recovered, 1) << "each failed start recovered the run again";
  EXPECT_FALSE(has_event(evs, v1::EVENT_KIND_INTERRUPTED, ""));
}

TEST_F(FaultTest, AnOutputHeldOpenElsewhereIsNotSetAsideAsDamaged) {
  // h5py without SWMR holds snapshots.h5 under HDF5's lock when the daemon restarts: the
  // resume cannot open it. It was once taken for a damaged file and moved aside; the run now
  // pauses until the reader is gone.
  const char* locking = std::getenv("HDF5_USE_FILE_LOCKING");
  if (locking && std::string(locking) == "FALSE") GTEST_SKIP() << "HDF5 file locking is off";
  start_daemon();
  submit("held", tiny_scene(3.0, 0.1, 2), true);
  const fs::path snaps = data_dir() / "runs" / "held" / "snapshots.h5";
  for (int i = 0; i < 1000 && !fs::exists(snaps); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(daemon_->terminate(), 0);  // closes the file (a running daemon holds its lock)
  const int fd = ::open(snaps.c_str(), O_RDONLY | O_CLOEXEC);  // not inherited by the daemon
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_SH | LOCK_NB), 0);
  start_daemon();
  v1::RunInfo info;
  for (int i = 0; i < 500; ++i) {  // queued, then PAUSED once the resume fails
    info = get("held");
    if (info.state() == v1::RUN_STATE_PAUSED || info.state() == v1::RUN_STATE_FINISHED) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(info.state(), v1::RUN_STATE_PAUSED);
  EXPECT_NE(info.last_error().find("another process has it open"), std::string::npos)
      << info.last_error();
  EXPECT_FALSE(fs::exists(snaps.string() + ".damaged"));
  ::close(fd);
  resume("held");
  const auto done = wait_for("held", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  EXPECT_EQ(done.state(), v1::RUN_STATE_FINISHED) << done.last_error();
  EXPECT_FALSE(fs::exists(snaps.string() + ".damaged"));
}

TEST_F(FaultTest, ASteerWhoseCheckpointWasLostIsReplayedAtItsStep) {
  // The daemon died while the steer's own checkpoint was written (that file and any later one
  // never reached the disk): the recovery resumes from the checkpoint before. It once applied
  // the new Omega there, at the resume step ("... at the resume"), and ran the stretch up to
  // the steer at the wrong speed; it now applies it again at the step the log holds.
  start_daemon();
  // Checkpoints at 0.5 and 1.0 revolutions, the steer after 0.6: the one before it stays in
  // the rotation (3 kept) however late the kill comes.
  submit("s", tiny_scene(2.0, 0.5), true);
  for (int i = 0; i < 1000 && get("s").samples() < 13; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  {
    v1::SetOmegaRequest req;
    req.set_run_id("s");
    req.set_omega(0.3);
    v1::RunInfo info;
    auto ctx = context();
    ASSERT_TRUE(stub_->SetOmega(ctx.get(), req, &info).ok());
  }
  std::int64_t steer_step = -1;
  for (int i = 0; i < 1000 && steer_step < 0; ++i) {
    for (const auto& e : events("s"))
      if (e.message() == "omega changed from 0.5 to 0.3") steer_step = e.step();
    if (steer_step < 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GT(steer_step, 0);
  daemon_->kill9();
  int older = 0;  // the steer's checkpoint is gone, or was never begun: the same case
  for (const auto& f : fs::directory_iterator(data_dir() / "runs" / "s" / "checkpoints")) {
    const std::string name = f.path().filename().string();
    if (!name.starts_with("ckpt-")) continue;
    if (std::stoll(name.substr(5)) >= steer_step) {
      fs::remove(f.path());
    } else {
      ++older;
    }
  }
  ASSERT_GE(older, 1);
  start_daemon();
  const auto done = wait_for("s", {v1::RUN_STATE_FINISHED, v1::RUN_STATE_FAILED});
  ASSERT_EQ(done.state(), v1::RUN_STATE_FINISHED) << done.last_error();
  int changes = 0;
  for (const auto& e : events("s")) {
    EXPECT_EQ(e.message().find("at the resume"), std::string::npos)
        << "step " << e.step() << ": " << e.message();
    if (e.message().starts_with("omega changed")) {
      ++changes;
      EXPECT_EQ(e.step(), steer_step) << e.message();
    }
  }
  EXPECT_EQ(changes, 1);  // the replay's milestone is the one logged before, not a second
}

TEST_F(FaultTest, RunDirectoriesTheRegistryDoesNotKnowAreNamedAtStart) {
  // A registry restored from an older copy: the runs it lacks are not served, and the daemon
  // once started without a word about them.
  fs::create_directories(data_dir() / "runs" / "lost-run" / "checkpoints");
  start_daemon();
  submit("known", tiny_scene(0.05), false);
  EXPECT_NE(daemon_->log().find("not in the registry"), std::string::npos) << daemon_->log();
  EXPECT_NE(daemon_->log().find("lost-run"), std::string::npos) << daemon_->log();
  daemon_->terminate();
  start_daemon();  // "known" is in the registry: not named
  const std::string log = daemon_->log();
  EXPECT_EQ(log.find("known"), std::string::npos) << log;
  EXPECT_NE(log.find("lost-run"), std::string::npos) << log;
}

TEST_F(FaultTest, UnusableDataDirectoryStopsTheDaemonCleanly) {
  std::string log;
  // A data directory that is a file.
  std::ofstream(tmp_.path() / "file") << "x";
  EXPECT_EQ(grancyl::test::run_grancyld_to_exit(
                {"--listen", "127.0.0.1:0", "--data-dir", (tmp_.path() / "file").string()}, log),
            1);
  EXPECT_FALSE(log.empty());
  // A registry that is not a database.
  fs::create_directories(tmp_.path() / "d");
  std::ofstream(tmp_.path() / "d" / "registry.sqlite3") << std::string(4096, 'z');
  EXPECT_EQ(grancyl::test::run_grancyld_to_exit(
                {"--listen", "127.0.0.1:0", "--data-dir", (tmp_.path() / "d").string()}, log),
            1);
  EXPECT_NE(log.find("registry"), std::string::npos) << log;
  // Two daemons on one data directory: the second refuses.
  start_daemon();
  EXPECT_EQ(grancyl::test::run_grancyld_to_exit(
                {"--listen", "127.0.0.1:0", "--data-dir", data_dir().string()}, log),
            1);
  EXPECT_NE(log.find("another grancyld"), std::string::npos) << log;
  // A second daemon on the first one's port, with data of its own: it must not share the port
  // (SO_REUSEPORT would let it, and clients would land on either).
  fs::create_directories(tmp_.path() / "second");
  EXPECT_EQ(
      grancyl::test::run_grancyld_to_exit(
          {"--listen", daemon_->address(), "--data-dir", (tmp_.path() / "second").string()}, log),
      1);
  EXPECT_NE(log.find("cannot listen on " + daemon_->address()), std::string::npos) << log;
  // Not a port: gRPC would bind 99999 - 65536.
  EXPECT_EQ(
      grancyl::test::run_grancyld_to_exit(
          {"--listen", "127.0.0.1:99999", "--data-dir", (tmp_.path() / "second").string()}, log),
      2);
  EXPECT_NE(log.find("the port must be a number in [0, 65535]"), std::string::npos) << log;
}

}  // namespace
