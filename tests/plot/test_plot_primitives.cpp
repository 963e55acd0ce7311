// Canvas, font, axes and colour-map building blocks of grancyl_plot.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "grancyl/plot/axes.hpp"
#include "grancyl/plot/canvas.hpp"
#include "grancyl/plot/colour_map.hpp"
#include "grancyl/plot/png_file.hpp"
#include "grancyl/plot/text.hpp"

namespace gp = grancyl::plot;

namespace {
// Files in `dir` whose name starts with `stem` + ".part": a writer's leftovers.
int leftovers(const std::filesystem::path& dir, const std::string& stem) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    n += e.path().filename().string().rfind(stem + ".part", 0) == 0;
  return n;
}
}  // namespace

TEST(PlotCanvas, FillRectAndClip) {
  gp::Canvas c(10, 8);
  c.set_clip({2, 2, 6, 6});
  c.fill_rect({0, 0, 10, 8}, gp::colours::kRed);
  EXPECT_EQ(c.at(1, 1), gp::colours::kWhite);
  EXPECT_EQ(c.at(2, 2), gp::colours::kRed);
  EXPECT_EQ(c.at(5, 5), gp::colours::kRed);
  EXPECT_EQ(c.at(6, 6), gp::colours::kWhite);
  c.reset_clip();
  c.set(-1, 3, gp::colours::kBlue);  // off the canvas: ignored
  EXPECT_THROW(c.at(10, 0), std::out_of_range);
}

TEST(PlotCanvas, LineCoversBothEnds) {
  gp::Canvas c(20, 20);
  c.line(2, 3, 17, 12, gp::colours::kBlack);
  EXPECT_EQ(c.at(2, 3), gp::colours::kBlack);
  EXPECT_EQ(c.at(17, 12), gp::colours::kBlack);
  EXPECT_EQ(c.at(17, 3), gp::colours::kWhite);
}

TEST(PlotText, DigitOneHasItsStem) {
  gp::Canvas c(10, 10);
  gp::draw_text(c, 1, 1, "1", gp::colours::kBlack);
  // The glyph's stem is its middle column, rows 0..6; the serif spans the bottom row.
  for (int row = 0; row < 7; ++row) EXPECT_EQ(c.at(1 + 2, 1 + row), gp::colours::kBlack) << row;
  EXPECT_EQ(c.at(1 + 1, 1 + 6), gp::colours::kBlack);
  EXPECT_EQ(c.at(1 + 0, 1 + 0), gp::colours::kWhite);
  EXPECT_EQ(gp::text_width("12", 1), 11);
  EXPECT_EQ(gp::text_width("12", 2), 22);
  EXPECT_EQ(gp::text_height(3), 21);
}

TEST(PlotText, UprightTextIsTallNotWide) {
  gp::Canvas c(40, 60);
  gp::draw_text_up(c, 20, 30, "ABCDE", gp::colours::kBlack);
  int x0 = 99, x1 = -1, y0 = 99, y1 = -1;
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 40; ++x)
      if (c.at(x, y) == gp::colours::kBlack)
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  EXPECT_LE(x1 - x0 + 1, 7);
  EXPECT_GE(y1 - y0 + 1, 25);
}

TEST(PlotAxes, NiceTicks) {
  const auto t = gp::nice_ticks(0, 1, 5);
  ASSERT_EQ(t.values.size(), 6u);
  EXPECT_DOUBLE_EQ(t.step, 0.2);
  EXPECT_DOUBLE_EQ(t.values.back(), 1.0);
  const auto r = gp::nice_range(3, 1617, 6);
  EXPECT_DOUBLE_EQ(r.lo, 0);
  EXPECT_DOUBLE_EQ(r.hi, 1800);
  EXPECT_EQ(gp::format_tick(0.25, 0.05), "0.25");
  EXPECT_EQ(gp::format_tick(1500, 500), "1500");
  EXPECT_EQ(gp::format_tick(-1e-17, 0.1), "0.0");
  const auto degenerate = gp::nice_ticks(2, 2);
  EXPECT_FALSE(degenerate.values.empty());
}

TEST(PlotAxes, MapsRangeOntoArea) {
  const gp::Axes ax({10, 20, 110, 70}, {0, 10}, {0, 1});
  EXPECT_DOUBLE_EQ(ax.px(0), 10);
  EXPECT_DOUBLE_EQ(ax.px(10), 109);
  EXPECT_DOUBLE_EQ(ax.py(1), 20);
  EXPECT_DOUBLE_EQ(ax.py(0), 69);
  EXPECT_NEAR(ax.x_at(ax.px(3.3)), 3.3, 1e-12);
  const gp::Axes depth({0, 0, 10, 11}, {0, 1}, {5, 0});  // 0 at the top
  EXPECT_DOUBLE_EQ(depth.py(0), 0);
  EXPECT_DOUBLE_EQ(depth.py(5), 10);
}

TEST(PlotColourMap, BlueWhiteRed) {
  const gp::FractionColourMap map{0.0, 0.6, 1.0};
  const gp::Rgb small = map(0.0), mixed = map(0.6), big = map(1.0);
  EXPECT_GT(small.b, small.r + 100);
  EXPECT_EQ(mixed, gp::colours::kWhite);
  EXPECT_GT(big.r, big.b + 100);
  EXPECT_EQ(map(-1.0), map.no_data);
  const gp::Rgb pale = map(0.8);  // halfway to red: lighter than full red
  EXPECT_GT(pale.g, big.g);
  EXPECT_GT(pale.r, pale.b);
}

TEST(PlotPng, RoundTrip) {
  gp::Canvas c(7, 5);
  c.set(0, 0, {1, 2, 3});
  c.set(6, 4, {250, 100, 7});
  const auto path = std::filesystem::path(::testing::TempDir()) / "grancyl_plot_roundtrip.png";
  gp::write_png(path, c);
  const gp::Canvas back = gp::read_png(path);
  EXPECT_EQ(back.width(), 7);
  EXPECT_EQ(back.height(), 5);
  EXPECT_EQ(back.rgb(), c.rgb());
  EXPECT_EQ(leftovers(path.parent_path(), path.filename().string()), 0);
  std::filesystem::remove(path);
  EXPECT_THROW(gp::write_png("/nonexistent-dir/x.png", c), std::runtime_error);
  EXPECT_THROW(gp::read_png("/nonexistent-dir/x.png"), std::runtime_error);
}

TEST(PlotPng, ErrorsNameTheFile) {
  const auto dir = std::filesystem::path(::testing::TempDir());
  try {
    gp::read_png(dir / "grancyl_plot_missing.png");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("grancyl_plot_missing.png"), std::string::npos);
  }
}

// A PNG is replaced only by a complete one, written beside it under a name of its own and
// renamed over it: no leftovers, the old file's permissions kept, and a failed write (here the
// target is a directory) leaves what was there.
TEST(PlotPng, ReplacesWholeFilesOnly) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "grancyl_plot_replace";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto path = dir / "live.png";
  gp::write_png(path, gp::Canvas(3, 2, gp::colours::kRed));
  std::filesystem::permissions(
      path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  const gp::Canvas next(5, 4, gp::colours::kBlue);
  gp::write_png(path, next);
  EXPECT_EQ(gp::read_png(path).rgb(), next.rgb());
  EXPECT_EQ(std::filesystem::status(path).permissions() & std::filesystem::perms::all,
            std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  EXPECT_EQ(leftovers(dir, "live.png"), 0);
  const auto taken = dir / "taken.png";
  std::filesystem::create_directories(taken / "inside");
  EXPECT_THROW(gp::write_png(taken, next), std::runtime_error);
  EXPECT_TRUE(std::filesystem::is_directory(taken / "inside"));
  EXPECT_EQ(leftovers(dir, "taken.png"), 0);
  std::filesystem::remove_all(dir);
}

TEST(PlotCanvas, BlendMixesByWeightAndIsClipped) {
  gp::Canvas c(4, 4, gp::Rgb{0, 0, 0});
  c.blend(1, 1, gp::Rgb{200, 100, 50}, 0.5);
  EXPECT_EQ(c.at(1, 1), (gp::Rgb{100, 50, 25}));
  c.blend(2, 2, gp::Rgb{200, 100, 50}, 3.0);  // weight clamped to 1
  EXPECT_EQ(c.at(2, 2), (gp::Rgb{200, 100, 50}));
  c.blend(3, 3, gp::Rgb{200, 100, 50}, std::nan(""));  // not a weight: unchanged
  EXPECT_EQ(c.at(3, 3), (gp::Rgb{0, 0, 0}));
  c.set_clip({0, 0, 1, 1});
  c.blend(1, 1, gp::colours::kWhite, 1.0);  // outside the clip: unchanged
  EXPECT_EQ(c.at(1, 1), (gp::Rgb{100, 50, 25}));
  c.blend(-1, 0, gp::colours::kWhite, 1.0);  // off the canvas: ignored
}
