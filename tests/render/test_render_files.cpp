// Rendering H5MD files: frame series, selections followed across frames, the command line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "grancyl/io/h5md.hpp"
#include "grancyl/plot/png_file.hpp"
#include "grancyl/render/cli.hpp"
#include "grancyl/render/series.hpp"
#include "grancyl/scene.hpp"

namespace gr = grancyl::render;
namespace gp = grancyl::plot;
namespace io = grancyl::io;

namespace {

class Scratch {
 public:
  Scratch() {
    const auto* t = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("grancyl-render-files-" + std::to_string(::getpid()) + "-" + t->name());
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& n) const { return path_ / n; }

 private:
  std::filesystem::path path_;
};

constexpr double kD = 20, kL = 40;

// A bed whose grains drift along +z by 2 per frame (wrapping), big for z < L/2 in frame 0.
grancyl::Frame drifting_frame(int f) {
  grancyl::Frame fr;
  fr.step = 1000 * f;
  fr.time = 5.0 * f;
  fr.revolutions = 0.5 * f;
  const double R = 0.5 * kD - 0.6;
  std::uint32_t id = 0;
  for (double z = 0.6; z < kL - 0.5; z += 1.0)
    for (double y = -R; y <= 0; y += 1.0)
      for (double x = -R; x <= R; x += 1.0) {
        if (x * x + y * y > R * R) continue;
        const bool big = z < 0.5 * kL;
        fr.id.push_back(id++);
        fr.x.push_back(static_cast<float>(x));
        fr.y.push_back(static_cast<float>(y));
        fr.z.push_back(static_cast<float>(std::fmod(z + 2.0 * f, kL - 0.5)));
        fr.vx.push_back(0.f);
        fr.vy.push_back(0.f);
        fr.vz.push_back(static_cast<float>(0.1 * x));
        fr.diameter.push_back(big ? 1.3f : 1.0f);
        fr.species.push_back(big ? 1 : 0);
      }
  return fr;
}

std::filesystem::path write_file(const Scratch& dir, int frames) {
  grancyl::Scene scene = grancyl::default_scene();
  scene.drum.diameter = kD;
  scene.drum.length = kL;
  const auto file = dir / "snap.h5md";
  io::H5mdWriter w(file, scene, {}, "name = \"demo\"\n[drum]\ndiameter = 20.0\n");
  for (int f = 0; f < frames; ++f) w.write(drifting_frame(f));
  return file;
}

int run_cli(std::vector<std::string> args) {
  args.insert(args.begin(), "grancyl-render");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return gr::render_main(static_cast<int>(argv.size()), argv.data());
}

gr::RenderOptions small_options(gr::View v) {
  gr::RenderOptions o;
  o.view = v;
  o.width = 320;
  o.height = 180;
  o.supersample = 1;
  o.threads = 1;
  return o;
}

}  // namespace

TEST(Series, EveryKthFrameBecomesANumberedSequence) {
  Scratch dir;
  const auto file = write_file(dir, 5);
  std::vector<std::size_t> frames_seen;
  gr::SeriesOptions s;
  s.on_written = [&](std::size_t, std::size_t k, const std::filesystem::path&) {
    frames_seen.push_back(k);
  };
  const int n = gr::render_file_series(file, dir / "out", 2, small_options(gr::View::kOblique), s);
  EXPECT_EQ(n, 3);
  EXPECT_EQ(frames_seen, (std::vector<std::size_t>{0, 2, 4}));
  for (const char* name : {"frame_000000.png", "frame_000001.png", "frame_000002.png"}) {
    const gp::Canvas img = gp::read_png(dir / "out" / name);
    EXPECT_EQ(img.width(), 320);
    EXPECT_EQ(img.height(), 180);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "frame_000003.png"));
  EXPECT_THROW(gr::render_file_series(file, dir / "o2", 0, small_options(gr::View::kTop)),
               std::invalid_argument);
}

TEST(Series, DrumAndRunIdComeFromTheFile) {
  Scratch dir;
  const auto file = write_file(dir, 1);
  const io::H5mdReader reader(file);
  EXPECT_EQ(gr::run_id_of(reader, file), "demo");
  const gr::DrumGeometry d = gr::drum_of(reader.info());
  EXPECT_EQ(d.diameter, kD);
  EXPECT_EQ(d.length, kL);
}

TEST(Series, SelectionIsFollowedIntoALaterFrame) {
  Scratch dir;
  const auto file = write_file(dir, 4);
  const io::H5mdReader reader(file);
  gr::Filters sel;
  sel.species = 1;
  sel.z_min = 5;
  sel.z_max = 10;
  const std::vector<std::uint32_t> ids = gr::select_ids(reader.frame(0), {kD, kL}, sel);
  ASSERT_FALSE(ids.empty());
  gr::RenderOptions o = small_options(gr::View::kOblique);
  o.filters.ids = ids;
  gr::RenderInfo info;
  gr::render_frame(reader, 3, o, {}, &info);
  EXPECT_EQ(info.drawn, ids.size());
  const io::SnapshotFrame f3 = reader.frame(3);
  long seen = 0;
  for (std::int32_t k : info.visible)
    if (k >= 0) {
      ++seen;
      ASSERT_TRUE(std::binary_search(ids.begin(), ids.end(), f3.id[k]));
      ASSERT_GE(f3.z[k], 5 + 6 - 1e-4);  // moved 3 frames x 2 along z
      ASSERT_LE(f3.z[k], 10 + 6 + 1e-4);
    }
  EXPECT_GT(seen, 100);
}

TEST(Series, ScalarColouringFromTheFrame) {
  Scratch dir;
  const auto file = write_file(dir, 2);
  const io::H5mdReader reader(file);
  gr::FrameStyle style;
  style.scalar = gr::ScalarField::kAxialVelocity;
  style.run_id = "demo";
  gr::RenderInfo info;
  const gp::Canvas img = gr::render_frame(reader, 1, small_options(gr::View::kAxial), style, &info);
  // vz = 0.1 x: low (blue) on the left, high (red) on the right of the axial view.
  long left_red = 0, right_red = 0;
  for (int y = 40; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const gr::Rgb c = img.at(x, y);
      if (c.r > 1.5 * c.b && c.r > 1.5 * c.g && c.r > 60)
        (x < img.width() / 2 ? left_red : right_red)++;
    }
  EXPECT_GT(right_red, 200);
  EXPECT_EQ(left_red, 0);
  style.scalar = gr::ScalarField::kStartZ;
  EXPECT_NO_THROW(gr::render_frame(reader, 1, small_options(gr::View::kTop), style));
  EXPECT_THROW(gr::render_frame(reader, 9, small_options(gr::View::kTop), style),
               std::invalid_argument);
}

TEST(Cli, SingleFrameSeriesAndErrors) {
  Scratch dir;
  const auto file = write_file(dir, 3).string();
  const auto one = (dir / "one.png").string();
  EXPECT_EQ(run_cli({file, "-o", one, "--view", "top", "--size", "320x200", "--species", "big",
                     "--supersample", "1", "-q"}),
            0);
  const gp::Canvas img = gp::read_png(one);
  EXPECT_EQ(img.width(), 320);
  EXPECT_EQ(img.height(), 200);

  // A directory output names the file after the frame index; negative frames count back.
  EXPECT_EQ(run_cli({file, "-o", (dir / "d").string(), "--frame", "-2", "--view", "slice",
                     "--slice-at", "0.1L", "--slice-width", "0.03L", "--size", "200x200", "-q"}),
            0);
  EXPECT_TRUE(std::filesystem::exists(dir / "d" / "frame_000001.png"));

  EXPECT_EQ(run_cli({file, "-o", (dir / "seq").string(), "--every", "1", "--view", "axial",
                     "--trim-ends", "0.1", "--colour", "vz", "--size", "200x120", "-q"}),
            0);
  EXPECT_TRUE(std::filesystem::exists(dir / "seq" / "frame_000002.png"));

  EXPECT_EQ(run_cli({file, "-o", (dir / "sel.png").string(), "--select-frame", "0", "--select-z",
                     "0.1L:0.3L", "--select-species", "big", "--save-ids",
                     (dir / "ids.txt").string(), "--size", "200x120", "-q"}),
            0);
  EXPECT_TRUE(std::filesystem::exists(dir / "ids.txt"));
  EXPECT_EQ(run_cli({file, "-o", (dir / "ids.png").string(), "--ids-file",
                     (dir / "ids.txt").string(), "--size", "200x120", "-q"}),
            0);

  EXPECT_EQ(run_cli({file, "-o", one, "--view", "sideways"}), 2);
  EXPECT_EQ(run_cli({file, "-o", one, "--frame", "7"}), 2);
  EXPECT_EQ(run_cli({file, "-o", one, "--z", "5"}), 2);
  EXPECT_EQ(run_cli({file, "-o", one, "--select-z", "30:31", "--select-species", "big"}), 2);
  EXPECT_EQ(run_cli({(dir / "missing.h5md").string(), "-o", one}), 2);
  // Parent directories are made; a plain file in the way is an output error.
  EXPECT_EQ(run_cli({file, "-o", (dir / "new" / "dir" / "x.png").string(), "-q"}), 0);
  EXPECT_EQ(run_cli({file, "-o", (dir / "one.png" / "x.png").string()}), 1);
  EXPECT_EQ(run_cli({file, "--info"}), 0);
}

TEST(Cli, OutOfRangeValuesAreSaidReadably) {
  // CLI11's PositiveNumber once answered --zoom 0 with "Value 0 not in range 0.000000 to"
  // and DBL_MAX in 309 digits, and let --zoom nan through.
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--zoom", "0"}, "--zoom: must be a number > 0, got 0"},
      {{"--zoom", "nan"}, "--zoom: must be a number > 0, got nan"},
      {{"--zoom", "-2"}, "--zoom: must be a number > 0, got -2"},
      {{"--every", "0"}, "--every: must be a whole number >= 1, got 0"},
      {{"--every", "-1"}, "--every: must be a whole number >= 1, got -1"},
      {{"--threads", "-1"}, "--threads: must be a whole number >= 0, got -1"},
      {{"--trim-ends", "0.6"}, "--trim-ends: must be a fraction in [0, 0.5], got 0.6"},
      {{"--supersample", "5"}, "--supersample: must be a whole number in [1, 4], got 5"},
  };
  for (const auto& [options, want] : cases) {
    gr::RenderArgs a;
    CLI::App app{"render", "grancyl-render"};
    gr::define_render_options(app, a);
    std::vector<std::string> args = {"grancyl-render", "snap.h5md", "-o", "x.png"};
    args.insert(args.end(), options.begin(), options.end());
    std::vector<char*> argv;
    for (auto& s : args) argv.push_back(s.data());
    try {
      app.parse(static_cast<int>(argv.size()), argv.data());
      ADD_FAILURE() << options[0] << " " << options[1] << " was accepted";
    } catch (const CLI::ValidationError& e) {
      EXPECT_EQ(std::string(e.what()), want);
    }
    EXPECT_EQ(run_cli({"snap.h5md", "-o", "x.png", options[0], options[1]}), 2);
  }
  // The values that are in range still parse.
  gr::RenderArgs a;
  CLI::App app{"render", "grancyl-render"};
  gr::define_render_options(app, a);
  std::vector<std::string> args = {"grancyl-render", "snap.h5md", "--zoom",        "0.5",
                                   "--every",        "3",         "--trim-ends",   "0",
                                   "--threads",      "0",         "--supersample", "4"};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  ASSERT_NO_THROW(app.parse(static_cast<int>(argv.size()), argv.data()));
  EXPECT_EQ(a.zoom, 0.5);
  EXPECT_EQ(a.every, 3u);
  EXPECT_EQ(a.supersample, 4);
}

TEST(Cli, SubcommandForAParentProgram) {
  Scratch dir;
  const auto file = write_file(dir, 2).string();
  CLI::App app{"parent", "grancyl-client"};
  app.require_subcommand(1);
  std::function<int()> action;
  CLI::App* cmd = gr::add_render_subcommand(app, action);
  EXPECT_EQ(cmd->get_name(), "render");
  const std::string out = (dir / "sub.png").string();
  std::vector<std::string> args = {"grancyl-client", "render", file,     "-o",     out,
                                   "--view",         "axial",  "--size", "160x90", "-q"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  app.parse(static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(action);
  EXPECT_EQ(action(), 0);
  EXPECT_EQ(gp::read_png(out).width(), 160);
}
