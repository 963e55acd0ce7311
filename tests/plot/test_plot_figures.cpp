// The three figure kinds, written to PNG, decoded with libpng and checked pixel by pixel
// against the data they were drawn from.
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "grancyl/plot/figures.hpp"

namespace gp = grancyl::plot;
namespace fs = std::filesystem;

namespace {

// Decoded independently of grancyl_plot's own reader.
struct Decoded {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  gp::Rgb at(double x, double y) const {
    const int xi = static_cast<int>(std::lround(x)), yi = static_cast<int>(std::lround(y));
    const std::size_t i = (static_cast<std::size_t>(yi) * width + xi) * 3;
    return {rgb.at(i), rgb.at(i + 1), rgb.at(i + 2)};
  }
};

Decoded decode(const fs::path& path) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  EXPECT_TRUE(png_image_begin_read_from_file(&image, path.c_str())) << path;
  image.format = PNG_FORMAT_RGB;
  Decoded d;
  d.width = static_cast<int>(image.width);
  d.height = static_cast<int>(image.height);
  d.rgb.resize(PNG_IMAGE_SIZE(image));
  EXPECT_TRUE(png_image_finish_read(&image, nullptr, d.rgb.data(), 0, nullptr)) << path;
  return d;
}

bool reddish(gp::Rgb c) {
  return c.r > c.b + 80 && c.r > c.g + 80;
}
bool bluish(gp::Rgb c) {
  return c.b > c.r + 80 && c.b > c.g + 60;
}

// Whether a pixel of exactly `c` lies within `radius` pixels of (x, y).
bool colour_near(const Decoded& d, double x, double y, gp::Rgb c, int radius = 2) {
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx)
      if (d.at(x + dx, y + dy) == c) return true;
  return false;
}

class PlotFigures : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("grancyl_plot_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// 40 samples of a 12-slice drum of length 120: big-rich in the lower half until revolution 20,
// then in the upper half; sample 36 has no data at all.
struct Pattern {
  std::vector<std::vector<double>> columns;
  std::vector<double> revolutions;
};

Pattern banded_pattern() {
  Pattern p;
  for (int i = 0; i < 40; ++i) {
    std::vector<double> col(12);
    for (int k = 0; k < 12; ++k) {
      const bool lower = k < 6;
      col[k] = (lower == (i < 20)) ? 0.9 : 0.1;
    }
    if (i == 35) col.assign(12, -1.0);
    p.columns.push_back(col);
    p.revolutions.push_back(i + 1.0);
  }
  return p;
}

}  // namespace

TEST_F(PlotFigures, SpacetimeShowsBigRichRedAndSmallRichBlue) {
  const Pattern p = banded_pattern();
  const fs::path file = dir_ / "axial.png";
  const gp::Axes ax =
      gp::write_spacetime_png(file, p.columns, p.revolutions, 120.0, "axial", "axial position");
  const Decoded d = decode(file);
  ASSERT_EQ(d.width, gp::SpacetimeOptions{}.width);
  ASSERT_EQ(d.height, gp::SpacetimeOptions{}.height);

  for (double rev : {2.0, 10.0, 19.0}) {
    EXPECT_TRUE(reddish(d.at(ax.px(rev), ax.py(25.0)))) << rev;  // slice 2: big-rich
    EXPECT_TRUE(bluish(d.at(ax.px(rev), ax.py(95.0)))) << rev;   // slice 9: small-rich
  }
  for (double rev : {22.0, 30.0, 40.0}) {
    EXPECT_TRUE(bluish(d.at(ax.px(rev), ax.py(25.0)))) << rev;
    EXPECT_TRUE(reddish(d.at(ax.px(rev), ax.py(95.0)))) << rev;
  }
  const gp::Rgb none = d.at(ax.px(36.0), ax.py(60.0));
  EXPECT_EQ(none, gp::colours::kLightGrey);
  // The colour bar beside the plot runs from red at the top to blue at the bottom.
  const gp::Rect& a = ax.area();
  const double bar_x = a.x1 + 12 * gp::SpacetimeOptions{}.font_scale;
  EXPECT_TRUE(reddish(d.at(bar_x, a.y0 + 1)));
  EXPECT_TRUE(bluish(d.at(bar_x, a.y1 - 2)));
  // Outside the plot area the picture is white apart from ink.
  EXPECT_EQ(d.at(2, 2), gp::colours::kWhite);
}

TEST_F(PlotFigures, SpacetimeDepthAxisPutsTheFirstBinOnTop) {
  const Pattern p = banded_pattern();
  gp::SpacetimeOptions o;
  o.origin_at_top = true;
  const fs::path file = dir_ / "radial.png";
  const gp::Axes ax =
      gp::write_spacetime_png(file, p.columns, p.revolutions, 12.0, "radial", "depth", o);
  const Decoded d = decode(file);
  const double top = ax.area().y0 + 5, bottom = ax.area().y1 - 5;
  EXPECT_NEAR(ax.py(0.0), ax.area().y0, 1e-9);
  EXPECT_TRUE(reddish(d.at(ax.px(5.0), top)));  // bin 0 (big-rich early) at the top
  EXPECT_TRUE(bluish(d.at(ax.px(5.0), bottom)));
  EXPECT_TRUE(bluish(d.at(ax.px(30.0), top)));
}

TEST_F(PlotFigures, SpacetimeWhiteAtTheReferenceFraction) {
  // A column at exactly the chosen centre is white; above it red, below it blue.
  gp::SpacetimeOptions o;
  o.centre = 0.7;
  const fs::path file = dir_ / "centre.png";
  const gp::Axes ax = gp::write_spacetime_png(file, {{0.7, 0.95, 0.3}}, {5.0}, 3.0, "", "", o);
  const Decoded d = decode(file);
  const double x = ax.px(5.0);
  EXPECT_EQ(d.at(x, ax.py(0.5)), gp::colours::kWhite);
  EXPECT_TRUE(reddish(d.at(x, ax.py(1.5))));
  EXPECT_TRUE(bluish(d.at(x, ax.py(2.5))));
}

TEST_F(PlotFigures, SeriesLinesPassThroughTheirData) {
  std::vector<double> x, sa, sr;
  for (int i = 0; i <= 100; ++i) {
    x.push_back(i * 10.0);
    sa.push_back(0.1 + 0.005 * i);  // rising to 0.6
    sr.push_back(0.4 - 0.003 * i);  // falling to 0.1
  }
  sr[60] = NAN;  // a gap in S_r
  const fs::path file = dir_ / "segregation.png";
  gp::SeriesOptions o;
  o.title = "segregation";
  const gp::Axes ax = gp::write_series_png(file, x, {sa, sr}, {"S_a", "S_r"}, o);
  const Decoded d = decode(file);
  const gp::Rgb ca = gp::series_colour(0), cr = gp::series_colour(1);
  ASSERT_NE(ca, cr);
  for (int i : {5, 20, 35, 50, 80, 95}) {
    EXPECT_TRUE(colour_near(d, ax.px(x[i]), ax.py(sa[i]), ca)) << "S_a at " << i;
    if (i != 60) {
      EXPECT_TRUE(colour_near(d, ax.px(x[i]), ax.py(sr[i]), cr)) << "S_r at " << i;
    }
  }
  // Nothing drawn where neither series goes.
  EXPECT_FALSE(colour_near(d, ax.px(100.0), ax.py(0.02), ca, 3));
  EXPECT_FALSE(colour_near(d, ax.px(100.0), ax.py(0.02), cr, 3));
  // The gap: no S_r pixels at sample 60 itself (its neighbours' segments stop short of it).
  EXPECT_FALSE(colour_near(d, ax.px(x[60]), ax.py(0.4 - 0.003 * 60), cr, 0));
  EXPECT_LE(ax.y_range().lo, 0.0);
  EXPECT_GE(ax.y_range().hi, 0.6);
}

TEST_F(PlotFigures, SeriesRejectsMismatchedLengths) {
  EXPECT_THROW(gp::render_series({1, 2, 3}, {{1, 2}}, {"a"}), std::invalid_argument);
}

TEST_F(PlotFigures, SurfaceProfileDrawsBigAndSmallPoints) {
  std::vector<double> x, small, big;
  for (int k = 0; k < 30; ++k) {
    x.push_back(-14.5 + k);
    small.push_back(0.4 * x.back() + 1.0);
    big.push_back(0.4 * x.back() + 0.2);  // centres of big particles sit a little lower
  }
  big[3] = NAN;  // no big particle in that column
  const fs::path file = dir_ / "surface.png";
  const gp::Axes ax = gp::write_surface_profile_png(file, x, small, big);
  const Decoded d = decode(file);
  for (int k : {0, 10, 20, 29}) {
    EXPECT_EQ(d.at(ax.px(x[k]), ax.py(small[k])), gp::kSmallColour) << k;
    EXPECT_EQ(d.at(ax.px(x[k]), ax.py(big[k])), gp::kBigColour) << k;
  }
  EXPECT_FALSE(colour_near(d, ax.px(x[3]), ax.py(0.4 * x[3] + 0.2), gp::kBigColour, 0));
  // Equal aspect: one unit is as many pixels across as up.
  EXPECT_NEAR(ax.px(1.0) - ax.px(0.0), ax.py(0.0) - ax.py(1.0), 1e-6);
}
