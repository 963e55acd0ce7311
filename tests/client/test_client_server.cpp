// grancyl-client against a real grancyld on a loopback port with a temporary data directory:
// every command, its output, its exit codes and its files.
#include <gtest/gtest.h>
#include <png.h>
#include <signal.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include "process.hpp"

namespace fs = std::filesystem;
using grancyl::test::BackgroundProcess;
using grancyl::test::ProcessResult;
using grancyl::test::read_text;
using grancyl::test::run_process;

namespace {

const std::string kClient = GRANCYL_CLIENT_BIN;
const std::string kDaemon = GRANCYLD_BIN;

// A drum small enough that a revolution takes well under a second on one core.
std::string tiny_scene(double revolutions) {
  return "name = \"tiny\"\n"
         "revolutions = " +
         std::to_string(revolutions) +
         "\n"
         "threads = 1\n"
         "[drum]\ndiameter = 8.0\nlength = 10.0\nomega = 0.2\n"
         "[fill]\nn = 150\ninitial = \"mixed\"\nseed = 3\n"
         "[output]\nsample_interval = 0.1\ncheckpoint_interval = 0.5\nsnapshot_every = 2\n";
}

class ClientServer : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("grancyl_client_it_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "data");
    start_daemon();
  }

  // (Re)starts grancyld on the test's data directory, with `extra` flags.
  void start_daemon(std::vector<std::string> extra = {}) {
    if (daemon_) {
      daemon_->signal(SIGTERM);
      daemon_->wait(std::chrono::seconds(30));
    }
    address_.clear();
    const fs::path port_file = dir_ / "port";
    fs::remove(port_file);
    std::vector<std::string> args{kDaemon,
                                  "--listen",
                                  "127.0.0.1:0",
                                  "--port-file",
                                  port_file.string(),
                                  "--data-dir",
                                  (dir_ / "data").string(),
                                  "--log-level",
                                  "warn",
                                  "--max-concurrent-runs",
                                  "2",
                                  "--threads-per-run",
                                  "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    daemon_ = std::make_unique<BackgroundProcess>(args, dir_, "grancyld");
    // grancyld writes the port file atomically ("PORT\n") once it serves.
    for (int i = 0; i < 600 && address_.empty(); ++i) {
      std::string port = read_text(port_file);
      if (!port.empty() && port.back() == '\n') {
        port.pop_back();
        address_ = "127.0.0.1:" + port;
        break;
      }
      ASSERT_EQ(daemon_->wait(std::chrono::milliseconds(0)), -1)
          << "grancyld exited: " << daemon_->err();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ASSERT_FALSE(address_.empty()) << "grancyld wrote no port file: " << daemon_->err();
  }

  void TearDown() override {
    if (daemon_) {
      daemon_->signal(SIGTERM);
      daemon_->wait(std::chrono::seconds(30));
    }
    daemon_.reset();
    fs::remove_all(dir_);
  }

  ProcessResult client(std::vector<std::string> args,
                       std::chrono::seconds timeout = std::chrono::seconds(120)) const {
    std::vector<std::string> full{kClient, "--server", address_, "--timeout", "20"};
    full.insert(full.end(), args.begin(), args.end());
    return run_process(full, timeout);
  }

  fs::path write_scene(const std::string& name, const std::string& text) const {
    const fs::path f = dir_ / name;
    std::ofstream(f) << text;
    return f;
  }

  // Submits and returns the run id the client printed.
  std::string submit(const std::string& scene_text, std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"submit", write_scene("scene.toml", scene_text).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = client(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::string id = r.out;
    while (!id.empty() && (id.back() == '\n' || id.back() == ' ')) id.pop_back();
    return id;
  }

  std::string state_of(const std::string& id) const {
    const auto r = client({"status", id});
    const std::smatch m = [&] {
      std::smatch mm;
      static const std::regex re("state:\\s+([a-z]+)");
      std::regex_search(r.out, mm, re);
      return mm;
    }();
    return m.size() > 1 ? m[1].str() : "?";
  }

  bool wait_for_state(const std::string& id, const std::string& state, int seconds = 60) const {
    for (int i = 0; i < seconds * 10; ++i) {
      if (state_of(id) == state) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }

  fs::path dir_;
  std::string address_;
  std::unique_ptr<BackgroundProcess> daemon_;
};

struct Png {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};

bool read_png(const fs::path& file, Png& p) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, file.c_str())) return false;
  image.format = PNG_FORMAT_RGB;
  p.width = static_cast<int>(image.width);
  p.height = static_cast<int>(image.height);
  p.rgb.resize(PNG_IMAGE_SIZE(image));
  return png_image_finish_read(&image, nullptr, p.rgb.data(), 0, nullptr) != 0;
}

int count_lines(const std::string& s, const std::string& containing) {
  int n = 0;
  std::size_t start = 0;
  while (start < s.size()) {
    const auto end = s.find('\n', start);
    const std::string line =
        s.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (line.find(containing) != std::string::npos) ++n;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return n;
}

}  // namespace

TEST_F(ClientServer, SubmitWatchEventsFetchPlot) {
  const std::string id = submit(tiny_scene(1.0), {"--start"});
  ASSERT_FALSE(id.empty());
  EXPECT_TRUE(std::regex_match(id, std::regex("[a-z0-9-]{1,64}"))) << id;

  // watch follows the run to its end: plain lines (stdout is not a terminal), exit 0.
  const auto w = client({"watch", id});
  EXPECT_EQ(w.exit_code, 0) << w.err;
  EXPECT_GE(count_lines(w.out, "S_a"), 1) << w.out;
  EXPECT_EQ(w.out.find('\r'), std::string::npos);  // no progress bar into a pipe
  EXPECT_NE(w.out.find("/1.00"), std::string::npos) << w.out;
  EXPECT_NE(w.err.find("finished"), std::string::npos) << w.err;
  EXPECT_EQ(state_of(id), "finished");

  const auto list = client({"list"});
  EXPECT_EQ(list.exit_code, 0) << list.err;
  EXPECT_NE(list.out.find(id), std::string::npos);
  EXPECT_NE(list.out.find("finished"), std::string::npos);
  EXPECT_NE(list.out.find("100.0%"), std::string::npos) << list.out;

  // status shows the segregation so far: the newest S_a, S_r and the S_r peak.
  const auto status = client({"status", id});
  EXPECT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("at revolution 1.00 ("), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("S_r peak:"), std::string::npos) << status.out;

  const auto status_json = client({"--json", "status", id});
  EXPECT_EQ(status_json.exit_code, 0);
  EXPECT_NE(status_json.out.find("\"state\":\"RUN_STATE_FINISHED\""), std::string::npos)
      << status_json.out;
  EXPECT_EQ(count_lines(status_json.out, "{"), 1);

  const auto ev = client({"events", id});
  EXPECT_EQ(ev.exit_code, 0) << ev.err;
  EXPECT_NE(ev.out.find("started"), std::string::npos) << ev.out;
  EXPECT_NE(ev.out.find("finished"), std::string::npos) << ev.out;
  // --follow on a finished run prints the log and ends by itself.
  const auto follow = client({"events", id, "--follow"}, std::chrono::seconds(30));
  EXPECT_FALSE(follow.timed_out);
  EXPECT_EQ(follow.exit_code, 0) << follow.err;
  EXPECT_EQ(follow.out, ev.out);

  // fetch: every artifact, byte for byte the size the server reports; a rerun skips them.
  const fs::path out = dir_ / "fetched";
  const auto f1 = client({"fetch", id, "--out", out.string(), "--chunk-kib", "4"});
  EXPECT_EQ(f1.exit_code, 0) << f1.err;
  const fs::path run_dir = dir_ / "data" / "runs" / id;
  int compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file() || e.path().filename() == ".grancyl-fetch") continue;
    const fs::path rel = fs::relative(e.path(), out);
    if (fs::exists(run_dir / rel)) {
      EXPECT_EQ(read_text(e.path()), read_text(run_dir / rel)) << rel;
      ++compared;
    }
  }
  EXPECT_GE(compared, 2) << f1.out;
  EXPECT_TRUE(fs::exists(out / "scene.toml")) << f1.out;
  const auto f2 = client({"fetch", id, "--out", out.string()});
  EXPECT_EQ(f2.exit_code, 0);
  EXPECT_EQ(count_lines(f2.out, "up to date"), count_lines(f1.out, "fetched")) << f2.out;

  // Cut a file short: the next fetch appends the rest instead of starting again.
  fs::path biggest;
  for (const auto& e : fs::recursive_directory_iterator(out))
    if (e.is_regular_file() && e.path().filename() != ".grancyl-fetch" &&
        (biggest.empty() || e.file_size() > fs::file_size(biggest)))
      biggest = e.path();
  ASSERT_FALSE(biggest.empty());
  const auto full_size = fs::file_size(biggest);
  const std::string original = read_text(biggest);
  fs::resize_file(biggest, full_size / 3);
  const auto f3 = client({"fetch", id, "--out", out.string(), "--chunk-kib", "1"});
  EXPECT_EQ(f3.exit_code, 0) << f3.err;
  EXPECT_EQ(count_lines(f3.out, "resumed at"), 1) << f3.out;
  EXPECT_EQ(read_text(biggest), original);
  const auto f4 = client({"--json", "fetch", id, "--out", out.string(), "--name", "scene.toml"});
  EXPECT_EQ(f4.exit_code, 0);
  EXPECT_EQ(count_lines(f4.out, "\"action\":\"up to date\""), 1) << f4.out;
  // Without the manifest nothing local is trusted: a same-size file of other bytes, and a
  // shorter one, are both downloaded again rather than kept or appended to.
  fs::remove(out / ".grancyl-fetch");
  const std::string scene = read_text(out / "scene.toml");
  { std::ofstream(out / "scene.toml", std::ios::trunc) << std::string(scene.size(), 'x'); }
  { std::ofstream(biggest, std::ios::trunc) << "garbage\n"; }
  const auto f5 = client({"fetch", id, "--out", out.string()});
  EXPECT_EQ(f5.exit_code, 0) << f5.err;
  EXPECT_EQ(count_lines(f5.out, "up to date"), 0) << f5.out;
  EXPECT_EQ(count_lines(f5.out, "resumed at"), 0) << f5.out;
  EXPECT_EQ(read_text(out / "scene.toml"), scene);
  EXPECT_EQ(read_text(biggest), original);

  // plot: the four pictures, and the axial space-time plot has colour in it.
  const fs::path pics = dir_ / "pics";
  const auto p = client({"plot", id, "--out", pics.string()});
  EXPECT_EQ(p.exit_code, 0) << p.err;
  for (const char* name :
       {"axial_spacetime.png", "radial_spacetime.png", "segregation.png", "surface_profile.png"}) {
    Png png;
    EXPECT_TRUE(read_png(pics / name, png)) << name << "\n" << p.out << p.err;
  }
  Png axial;
  ASSERT_TRUE(read_png(pics / "axial_spacetime.png", axial));
  int coloured = 0;
  for (std::size_t i = 0; i + 2 < axial.rgb.size(); i += 3)
    coloured += std::abs(int(axial.rgb[i]) - int(axial.rgb[i + 2])) > 40;
  EXPECT_GT(coloured, 500);

  // plot --file on the fetched time series gives the same space-time picture size.
  fs::path series;
  for (const auto& e : fs::recursive_directory_iterator(out))
    if (e.path().extension() == ".h5" &&
        e.path().filename().string().find("timeseries") != std::string::npos)
      series = e.path();
  if (!series.empty()) {
    const auto pf = client({"plot", "--file", series.string(), "--out", (dir_ / "pics2").string()});
    if (pf.err.find("without HDF5") == std::string::npos) {
      EXPECT_EQ(pf.exit_code, 0) << pf.err;
      EXPECT_TRUE(fs::exists(dir_ / "pics2" / "axial_spacetime.png"));
      EXPECT_TRUE(fs::exists(dir_ / "pics2" / "segregation.png"));
    }
  }

  // snapshot: an HDF5 file (signature checked) with the selected particles.
  const fs::path snap = dir_ / "snap.h5";
  const auto s = client({"snapshot", id, "--out", snap.string(), "--species", "big"},
                        std::chrono::seconds(60));
  if (s.err.find("without HDF5") == std::string::npos) {
    EXPECT_EQ(s.exit_code, 0) << s.err;
    EXPECT_EQ(read_text(snap).substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8));
    EXPECT_NE(s.out.find("wrote"), std::string::npos);
    // Two filters: the file holds the ids received and says what chose them (stored as a
    // plain string attribute, so it can be found in the bytes).
    const fs::path both = dir_ / "both.h5";
    const auto b =
        client({"snapshot", id, "--out", both.string(), "--fraction", "0.5", "--slab", "0:1000"},
               std::chrono::seconds(60));
    EXPECT_EQ(b.exit_code, 0) << b.err;
    EXPECT_NE(read_text(both).find("chosen by grancyld as fraction 0.5, axial slab z in [0, 1000]"),
              std::string::npos);
  } else {
    EXPECT_EQ(s.exit_code, 2);
  }
}

TEST_F(ClientServer, ControlCommands) {
  const std::string id = submit(tiny_scene(100000.0));
  ASSERT_FALSE(id.empty());
  EXPECT_EQ(state_of(id), "submitted");
  // Nothing will come from a run nobody started: snapshot says so rather than waiting.
  auto r =
      client({"snapshot", id, "--out", (dir_ / "never.h5md").string()}, std::chrono::seconds(30));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("grancyl-client start " + id), std::string::npos) << r.err;
  r = client({"start", id});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(wait_for_state(id, "running"));

  r = client({"checkpoint", id, "--wait"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(id + ": "), std::string::npos) << r.out;

  r = client({"pause", id, "--wait"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(wait_for_state(id, "paused"));
  // Watching a paused run ends at once (exit 3, with the way on), not when someone resumes it.
  r = client({"watch", id}, std::chrono::seconds(30));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("grancyl-client resume " + id), std::string::npos) << r.err;
  r = client({"--json", "resume", id});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"run_id\":\"" + id + "\""), std::string::npos) << r.out;
  EXPECT_TRUE(wait_for_state(id, "running"));

  // Steering: the new Omega is logged; a drum at rest is refused by the client (exit 2) before
  // the server is asked (tests/server/test_limits.cpp has the server's own refusal).
  r = client({"steer", id, "-0.4"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(id + ": "), std::string::npos) << r.out;
  EXPECT_EQ(r.err.find("warning:"), std::string::npos) << r.err;
  // A steer past the paper's regime says so, as a submitted scene's Omega would.
  r = client({"steer", id, "2"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: drum.omega: Froude number"), std::string::npos) << r.err;
  r = client({"steer", id, "-0.4"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = client({"steer", id, "0"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("omega must be a finite non-zero number"), std::string::npos) << r.err;
  r = client({"steer", id, "fast"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  const auto steered = client({"events", id});
  EXPECT_NE(steered.out.find("omega = -0.4"), std::string::npos) << steered.out;

  // Ctrl-C on watch stops watching and leaves the run running.
  BackgroundProcess watch({kClient, "--server", address_, "watch", id}, dir_, "watch");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  watch.signal(SIGINT);
  EXPECT_EQ(watch.wait(std::chrono::seconds(20)), 0) << watch.err();
  EXPECT_GE(count_lines(watch.out(), "S_a"), 1) << watch.out();
  EXPECT_NE(watch.err().find("left running"), std::string::npos) << watch.err();
  EXPECT_EQ(state_of(id), "running");

  r = client({"cancel", id});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(wait_for_state(id, "cancelled"));
  const auto list = client({"list", "--state", "cancelled"});
  EXPECT_NE(list.out.find(id), std::string::npos) << list.out;
  const auto none = client({"list", "--state", "running"});
  EXPECT_EQ(none.out.find(id), std::string::npos) << none.out;

  // Control of a run in a terminal state is refused by the server: exit 3.
  r = client({"pause", id});
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.err.find("FAILED_PRECONDITION"), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err, "grancyl-client:"), 1);
}

TEST_F(ClientServer, SubmitWaitAndServerErrors) {
  const auto wait = client(
      {"submit", write_scene("w.toml", tiny_scene(0.3)).string(), "--wait", "--id", "wait-run"});
  EXPECT_EQ(wait.exit_code, 0) << wait.err;
  EXPECT_EQ(wait.out, "wait-run\n");  // progress goes to stderr
  EXPECT_NE(wait.err.find("finished"), std::string::npos) << wait.err;
  // With --json, stdout holds the final RunInfo alone (`... | jq -r .run_id` gives one line).
  const auto json_wait =
      client({"--json", "submit", write_scene("w.toml", tiny_scene(0.3)).string(), "--wait", "--id",
              "wait-json"});
  EXPECT_EQ(json_wait.exit_code, 0) << json_wait.err;
  EXPECT_EQ(count_lines(json_wait.out, "{"), 1) << json_wait.out;
  EXPECT_NE(json_wait.out.find("\"run_id\":\"wait-json\""), std::string::npos) << json_wait.out;
  EXPECT_NE(json_wait.out.find("RUN_STATE_FINISHED"), std::string::npos) << json_wait.out;

  // Same id again: ALREADY_EXISTS from the server.
  const auto dup =
      client({"submit", write_scene("w.toml", tiny_scene(0.3)).string(), "--id", "wait-run"});
  EXPECT_EQ(dup.exit_code, 3);
  EXPECT_NE(dup.err.find("ALREADY_EXISTS"), std::string::npos) << dup.err;

  // An invalid scene names the field.
  const auto bad = client({"submit", write_scene("bad.toml", "[fill]\nrho = 0.95\n").string()});
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find("INVALID_ARGUMENT"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("fill.rho"), std::string::npos) << bad.err;

  const auto validate =
      client({"submit", write_scene("v.toml", tiny_scene(2)).string(), "--validate"});
  EXPECT_EQ(validate.exit_code, 0) << validate.err;
  EXPECT_NE(validate.out.find("[drum]"), std::string::npos) << validate.out;
  EXPECT_EQ(validate.err.find("warning"), std::string::npos) << validate.err;
  // A scene that validates but is likely to blow up: the server's warnings reach stderr.
  const std::string soft_scene = tiny_scene(2) + "[forces]\nk_n = 100.0\n";
  const auto soft = client({"submit", write_scene("s.toml", soft_scene).string(), "--validate"});
  EXPECT_EQ(soft.exit_code, 0) << soft.err;
  EXPECT_NE(soft.err.find("warning: forces.k_n: k_n = 100 is soft"), std::string::npos) << soft.err;

  const auto missing = client({"status", "no-such-run"});
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.err.find("NOT_FOUND"), std::string::npos) << missing.err;
  EXPECT_NE(missing.err.find("grancyl-client list"), std::string::npos) << missing.err;

  const auto list_json = client({"--json", "list"});
  EXPECT_EQ(list_json.exit_code, 0);
  EXPECT_EQ(list_json.out.rfind("{\"runs\":[", 0), 0u) << list_json.out;
}

TEST_F(ClientServer, RenderLiveRunAndFile) {
  const std::string id = submit(tiny_scene(1.0), {"--start"});
  ASSERT_FALSE(id.empty());
  ASSERT_TRUE(wait_for_state(id, "finished"));
  // A live run through the snapshot stream: a picture of the drum.
  const fs::path live = dir_ / "live.png";
  const auto r =
      client({"render", "--run", id, "--view", "axial", "--size", "320x240", "-o", live.string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  Png png;
  ASSERT_TRUE(read_png(live, png));
  EXPECT_EQ(png.width, 320);
  // Lit grains: some pixels far from the dark background.
  int bright = 0;
  for (std::size_t k = 0; k + 2 < png.rgb.size(); k += 3)
    bright += png.rgb[k] + png.rgb[k + 1] + png.rgb[k + 2] > 300;
  EXPECT_GT(bright, 100);
  // Neither a file nor --run: a usage error.
  EXPECT_EQ(client({"render", "-o", live.string()}).exit_code, 2);
}

// A frame larger than the server sends in one message (here 64 KiB, 3,000 grains with
// velocities about 100 kB) reaches `snapshot` in parts, joined into one file with every grain.
TEST_F(ClientServer, SnapshotOfAFrameLargerThanOneMessage) {
  start_daemon({"--max-send-message-bytes", "65536"});
  const std::string id = submit(
      "name = \"wide\"\nrevolutions = 0.02\nthreads = 1\n"
      "[drum]\ndiameter = 24.0\nlength = 24.0\nomega = 0.5\n"
      "[fill]\nn = 3000\nseed = 5\n[output]\nsample_interval = 0.01\n",
      {"--start"});
  ASSERT_FALSE(id.empty());
  ASSERT_TRUE(wait_for_state(id, "finished", 120)) << state_of(id);
  const fs::path snap = dir_ / "wide.h5";
  const auto s = client({"snapshot", id, "--out", snap.string()}, std::chrono::seconds(60));
  if (s.err.find("without HDF5") != std::string::npos) GTEST_SKIP() << "client built without HDF5";
  EXPECT_EQ(s.exit_code, 0) << s.err;
  EXPECT_NE(s.out.find("3000 of 3000 particles"), std::string::npos) << s.out;
}
