// Renderer tests: pictures checked pixel by pixel, through the decoded PNG and through the
// per-pixel record of which particle is seen (RenderInfo::visible).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "grancyl/plot/png_file.hpp"
#include "grancyl/render/renderer.hpp"

namespace gr = grancyl::render;
namespace gp = grancyl::plot;

namespace {

class Scratch {
 public:
  Scratch() {
    const auto* t = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ =
        std::filesystem::temp_directory_path() / ("grancyl-render-" + std::to_string(::getpid()) +
                                                  "-" + t->test_suite_name() + "." + t->name());
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::filesystem::path operator/(const std::string& n) const { return path_ / n; }

 private:
  std::filesystem::path path_;
};

// A bed on a jittered cubic lattice inside the bore, under the surface y = slope * x + top.
struct Bed {
  std::vector<double> x, y, z, d, scalar;
  std::vector<std::uint8_t> species;
  std::vector<std::uint32_t> id;
  gr::ParticleView view() const {
    gr::ParticleView v;
    v.x = x;
    v.y = y;
    v.z = z;
    v.diameter = d;
    v.species = species;
    v.id = id;
    if (!scalar.empty()) v.scalar = scalar;
    return v;
  }
  void add(double px, double py, double pz, double dia, int s) {
    x.push_back(px);
    y.push_back(py);
    z.push_back(pz);
    d.push_back(dia);
    species.push_back(static_cast<std::uint8_t>(s));
    id.push_back(static_cast<std::uint32_t>(1000 + id.size()));  // ids are not indices
  }
};

const gr::DrumGeometry kDrum{20.0, 40.0};

// Big grains (species 1) for z < L/2, small for z > L/2: the two-band state.
Bed two_band_bed(double slope = 0.4, double top = 0.0) {
  Bed b;
  const double R = 0.5 * kDrum.diameter - 0.6;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> j(-0.05, 0.05);
  for (double z = 0.6; z < kDrum.length - 0.5; z += 1.0)
    for (double y = -R; y <= R; y += 1.0)
      for (double x = -R; x <= R; x += 1.0) {
        if (x * x + y * y > R * R || y > slope * x + top) continue;
        const int s = z < 0.5 * kDrum.length ? 1 : 0;
        b.add(x + j(rng), y + j(rng), z + j(rng), s ? 1.3 : 1.0, s);
      }
  return b;
}

gr::RenderOptions plain(gr::View v) {
  gr::RenderOptions o;
  o.view = v;
  o.width = 400;
  o.height = 240;
  o.supersample = 1;
  o.legend = false;
  o.outline = false;
  o.threads = 1;
  return o;
}

enum class Hue { kBackground, kGold, kSilver, kRed, kBlue, kOther };

// The paper palette: gold is saturated with r >= g >= b, silver nearly grey.
Hue paper_hue(gr::Rgb c) {
  const int mx = std::max({c.r, c.g, c.b}), mn = std::min({c.r, c.g, c.b});
  if (mx < 45) return Hue::kBackground;
  const double sat = static_cast<double>(mx - mn) / mx;
  if (sat < 0.15) return Hue::kSilver;
  if (sat > 0.35 && c.r >= c.g && c.g >= c.b) return Hue::kGold;
  return Hue::kOther;
}

// The scalar map's ends: blue (low) and red (high).
Hue scalar_hue(gr::Rgb c) {
  const int mx = std::max({c.r, c.g, c.b});
  if (mx < 45) return Hue::kBackground;
  if (c.r > 1.5 * c.b && c.r > 1.5 * c.g) return Hue::kRed;
  if (c.b > 1.5 * c.r) return Hue::kBlue;
  return Hue::kOther;
}

gp::Canvas png_round_trip(const gp::Canvas& img, const Scratch& dir, const std::string& name) {
  gp::write_png(dir / name, img);
  return gp::read_png(dir / name);
}

}  // namespace

TEST(Render, TopViewShowsTheTwoBandsInTheirHalves) {
  Scratch dir;
  const Bed bed = two_band_bed();
  gr::RenderInfo info;
  const gp::Canvas img =
      png_round_trip(gr::render(bed.view(), kDrum, plain(gr::View::kTop), &info), dir, "t.png");
  ASSERT_TRUE(info.surface_fitted);
  EXPECT_NEAR(info.surface_slope, 0.4, 0.1);
  // Looking down the surface normal; the drum axis runs left to right.
  EXPECT_NEAR(info.toward[0], -info.surface_slope / std::hypot(1.0, info.surface_slope), 1e-9);
  EXPECT_DOUBLE_EQ(info.right[2], 1.0);

  long silver[2] = {0, 0}, gold[2] = {0, 0}, other = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const int half = x < img.width() / 2 ? 0 : 1;
      switch (paper_hue(img.at(x, y))) {
        case Hue::kSilver:
          ++silver[half];
          break;
        case Hue::kGold:
          ++gold[half];
          break;
        case Hue::kBackground:
          break;
        default:
          ++other;
      }
      // Exact: the particle seen left of the middle is big, right of it small (one column of
      // slack where the bands meet).
      const std::int32_t k = info.visible[static_cast<std::size_t>(y) * img.width() + x];
      if (k >= 0 && std::abs(x - img.width() / 2) > 4) {
        EXPECT_EQ(bed.species[k], half == 0 ? 1 : 0) << "pixel " << x << "," << y;
      }
    }
  EXPECT_GT(silver[0], 5000);          // big (silver) on the left, z < L/2
  EXPECT_GT(gold[1], 5000);            // small (gold) on the right
  EXPECT_LT(gold[0], silver[0] / 50);  // big grains reach a little past z = L/2
  EXPECT_LT(silver[1], gold[1] / 20);
  EXPECT_EQ(other, 0);
}

TEST(Render, SpeciesFilterLeavesNoPixelOfTheOtherColour) {
  Scratch dir;
  Bed bed = two_band_bed();
  // Mix the species everywhere so that a leak would show.
  for (std::size_t i = 0; i < bed.species.size(); i += 3) bed.species[i] ^= 1;
  for (int s : {0, 1}) {
    for (gr::View v : {gr::View::kOblique, gr::View::kTop, gr::View::kAxial}) {
      gr::RenderOptions o = plain(v);
      o.filters.species = s;
      gr::RenderInfo info;
      const gp::Canvas img = png_round_trip(gr::render(bed.view(), kDrum, o, &info), dir, "s.png");
      EXPECT_EQ(info.drawn,
                static_cast<std::size_t>(std::count(bed.species.begin(), bed.species.end(), s)));
      long wanted = 0, unwanted = 0;
      for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) {
          const Hue h = paper_hue(img.at(x, y));
          if (h == (s == 1 ? Hue::kSilver : Hue::kGold)) ++wanted;
          if (h == (s == 1 ? Hue::kGold : Hue::kSilver)) ++unwanted;
        }
      for (std::int32_t k : info.visible)
        if (k >= 0) {
          ASSERT_EQ(bed.species[k], s);
        }
      EXPECT_GT(wanted, 1000) << gr::view_name(v) << " species " << s;
      EXPECT_EQ(unwanted, 0) << gr::view_name(v) << " species " << s;
    }
  }
}

TEST(Render, SliceShowsOnlyParticlesInsideIt) {
  Scratch dir;
  Bed bed = two_band_bed();
  const double zc = 12.0, t = 3.0;
  bed.scalar.resize(bed.x.size());
  for (std::size_t i = 0; i < bed.x.size(); ++i)
    bed.scalar[i] = std::abs(bed.z[i] - zc) <= 0.5 * t ? 0.0 : 1.0;  // inside blue, outside red
  gr::RenderOptions o = plain(gr::View::kSlice);
  o.slice_z = zc;
  o.slice_thickness = t;
  o.colour = gr::ColourMode::kScalar;
  o.scalar_min = 0;
  o.scalar_max = 1;
  gr::RenderInfo info;
  const gp::Canvas img = png_round_trip(gr::render(bed.view(), kDrum, o, &info), dir, "sl.png");
  long blue = 0, red = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const Hue h = scalar_hue(img.at(x, y));
      blue += h == Hue::kBlue;
      red += h == Hue::kRed;
    }
  EXPECT_GT(blue, 5000);
  EXPECT_EQ(red, 0);
  const auto inside =
      static_cast<std::size_t>(std::count(bed.scalar.begin(), bed.scalar.end(), 0.0));
  EXPECT_EQ(info.drawn, inside);
  for (std::int32_t k : info.visible)
    if (k >= 0) {
      ASSERT_LE(std::abs(bed.z[k] - zc), 0.5 * t);
    }

  // The same slab through an axial range in the oblique view.
  gr::RenderOptions ob = plain(gr::View::kOblique);
  ob.colour = gr::ColourMode::kScalar;
  ob.scalar_min = 0;
  ob.scalar_max = 1;
  ob.filters.z_min = zc - 0.5 * t;
  ob.filters.z_max = zc + 0.5 * t;
  const gp::Canvas img2 = gr::render(bed.view(), kDrum, ob, &info);
  red = blue = 0;
  for (int y = 0; y < img2.height(); ++y)
    for (int x = 0; x < img2.width(); ++x) {
      const Hue h = scalar_hue(img2.at(x, y));
      blue += h == Hue::kBlue;
      red += h == Hue::kRed;
    }
  EXPECT_GT(blue, 500);
  EXPECT_EQ(red, 0);
}

TEST(Render, EndTrimAndIdFilters) {
  Bed bed = two_band_bed();
  gr::RenderOptions o = plain(gr::View::kAxial);
  o.filters.end_trim = 0.1;
  gr::RenderInfo info;
  gr::render(bed.view(), kDrum, o, &info);
  long seen = 0;
  for (std::int32_t k : info.visible)
    if (k >= 0) {
      ++seen;
      ASSERT_GE(bed.z[k], 0.1 * kDrum.length);
      ASSERT_LE(bed.z[k], 0.9 * kDrum.length);
    }
  EXPECT_GT(seen, 5000);

  gr::RenderOptions ids = plain(gr::View::kOblique);
  for (std::size_t i = 0; i < bed.id.size(); i += 7) ids.filters.ids.push_back(bed.id[i]);
  std::reverse(ids.filters.ids.begin(), ids.filters.ids.end());  // any order
  gr::render(bed.view(), kDrum, ids, &info);
  EXPECT_EQ(info.drawn, ids.filters.ids.size());
  seen = 0;
  for (std::int32_t k : info.visible)
    if (k >= 0) {
      ++seen;
      ASSERT_EQ(k % 7, 0);
    }
  EXPECT_GT(seen, 100);
}

TEST(Render, NearSphereOccludesFarOne) {
  // Along the axis from the z = L end: larger z is nearer. Either array order.
  for (bool near_first : {true, false}) {
    Bed b;
    if (near_first) b.add(0, 0, 30, 4, 0);
    b.add(0, 0, 10, 8, 1);  // far and bigger: its rim shows around the near one
    if (!near_first) b.add(0, 0, 30, 4, 0);
    const std::int32_t near = near_first ? 0 : 1, far = 1 - near;
    gr::RenderInfo info;
    const gp::Canvas img = gr::render(b.view(), kDrum, plain(gr::View::kAxial), &info);
    auto seen_at = [&](double x, double y, double z) {
      const auto p = info.to_pixel(x, y, z);
      return info
          .visible[static_cast<std::size_t>(p[1]) * img.width() + static_cast<std::size_t>(p[0])];
    };
    EXPECT_EQ(seen_at(0, 0, 0), near);
    EXPECT_EQ(paper_hue(img.at(static_cast<int>(info.to_pixel(0, 0, 0)[0]),
                               static_cast<int>(info.to_pixel(0, 0, 0)[1]))),
              Hue::kGold);
    EXPECT_EQ(seen_at(3.0, 0, 0), far);  // outside the near disc, inside the far one
    EXPECT_EQ(seen_at(0, -3.0, 0), far);
    EXPECT_EQ(seen_at(5.0, 0, 0), -1);
  }
}

TEST(Render, IntersectingSpheresUsePerPixelDepth) {
  // A's centre is nearer, but near A's rim B's surface is in front: one depth per disc would
  // show A there.
  Bed b;
  b.add(0, 0, 20, 4, 0);  // A: radius 2, centre depth 20
  b.add(1, 0, 19, 4, 1);  // B: radius 2, centre depth 19
  gr::RenderInfo info;
  gr::RenderOptions o = plain(gr::View::kAxial);
  const gp::Canvas img = gr::render(b.view(), kDrum, o, &info);
  auto seen_at = [&](double x) {
    const auto p = info.to_pixel(x, 0, 0);
    return info
        .visible[static_cast<std::size_t>(p[1]) * img.width() + static_cast<std::size_t>(p[0])];
  };
  EXPECT_EQ(seen_at(0.0), 0);   // depth A 22.0, B 20.7
  EXPECT_EQ(seen_at(1.95), 1);  // depth A 20.44, B 20.76
  EXPECT_EQ(seen_at(2.6), 1);   // outside A
  // A single switch from A to B along the line through both centres (the surfaces cross
  // near x = 1.83).
  int switches = 0;
  std::int32_t last = seen_at(-1.5);
  for (double x = -1.5; x < 2.9; x += 0.05) {
    const std::int32_t k = seen_at(x);
    if (k != last) ++switches;
    last = k;
  }
  EXPECT_EQ(switches, 1);
}

TEST(Render, ThreadCountDoesNotChangeThePicture) {
  const Bed bed = two_band_bed();
  gr::RenderOptions o = plain(gr::View::kOblique);
  o.supersample = 2;
  o.outline = true;
  o.legend = true;
  o.legend_lines = {"RUN X", "REV 12.5"};
  const gp::Canvas one = gr::render(bed.view(), kDrum, o);
  o.threads = 2;
  const gp::Canvas two = gr::render(bed.view(), kDrum, o);
  EXPECT_EQ(one.rgb(), two.rgb());
}

TEST(Render, OutlineAndLegendAreDrawn) {
  const Bed empty;
  gr::RenderOptions o = plain(gr::View::kOblique);
  o.outline = true;
  gr::RenderInfo info;
  const gp::Canvas img = gr::render(empty.view(), kDrum, o, &info);
  // The near silhouette line at the drum's middle.
  const double th = std::atan2(-info.toward[0], info.toward[1]);
  long lit = 0;
  for (double a : {th, th + M_PI}) {
    const auto p = info.to_pixel(10 * std::cos(a), 10 * std::sin(a), 20);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const gr::Rgb c = img.at(static_cast<int>(p[0]) + dx, static_cast<int>(p[1]) + dy);
        if (!(c == o.background)) ++lit;
      }
  }
  EXPECT_GT(lit, 2);
  // Nothing but background far from the outline.
  EXPECT_EQ(img.at(2, img.height() - 2), o.background);

  o.legend = true;
  o.legend_lines = {"RUN A", "REV 1620.0"};
  const gp::Canvas with_legend = gr::render(empty.view(), kDrum, o, &info);
  long text = 0;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 200; ++x) text += with_legend.at(x, y).r > 200;
  EXPECT_GT(text, 50);
  EXPECT_NE(info.filter_text.find("OBLIQUE VIEW"), std::string::npos);
}

TEST(Render, DescribesFilters) {
  gr::RenderOptions o;
  o.view = gr::View::kSlice;
  o.slice_z = 60;
  o.slice_thickness = 4;
  o.filters.species = 1;
  o.filters.end_trim = 0.1;
  o.filters.ids = {1, 2, 3};
  const std::string s = gr::describe(o, {30, 120});
  EXPECT_NE(s.find("SLICE Z 58-62"), std::string::npos) << s;
  EXPECT_NE(s.find("BIG ONLY"), std::string::npos) << s;
  EXPECT_NE(s.find("ENDS 0.1L REMOVED"), std::string::npos) << s;
  EXPECT_NE(s.find("3 SELECTED IDS"), std::string::npos) << s;
}

TEST(Render, RejectsBadInput) {
  const Bed bed = two_band_bed();
  gr::RenderOptions o = plain(gr::View::kTop);
  o.colour = gr::ColourMode::kScalar;  // no scalars given
  EXPECT_THROW(gr::render(bed.view(), kDrum, o), std::invalid_argument);
  o = plain(gr::View::kTop);
  o.width = 3;
  EXPECT_THROW(gr::render(bed.view(), kDrum, o), std::invalid_argument);
  gr::ParticleView v = bed.view();
  v.y = v.y.subspan(1);
  EXPECT_THROW(gr::render(v, kDrum, plain(gr::View::kTop)), std::invalid_argument);
}

TEST(Render, ScalarRangeIgnoresAFewOutliers) {
  Bed bed = two_band_bed();
  bed.scalar.resize(bed.x.size());
  for (std::size_t i = 0; i < bed.x.size(); ++i) bed.scalar[i] = (i % 100) / 99.0;
  bed.scalar[5] = 1e6;  // a grain in flight
  gr::RenderOptions o = plain(gr::View::kOblique);
  o.colour = gr::ColourMode::kScalar;
  gr::RenderInfo info;
  gr::render(bed.view(), kDrum, o, &info);
  EXPECT_NEAR(info.scalar_min, 0.0, 0.02);
  EXPECT_NEAR(info.scalar_max, 1.0, 0.02);
  o.scalar_max = 5;
  gr::render(bed.view(), kDrum, o, &info);
  EXPECT_EQ(info.scalar_max, 5);
}

TEST(ColourMap, EndsAndNames) {
  const gr::Rgb lo = gr::colour_map(0), hi = gr::colour_map(1);
  EXPECT_GT(lo.b, lo.r);
  EXPECT_GT(hi.r, hi.b);
  EXPECT_EQ(gr::colour_map(-5), lo);
  EXPECT_EQ(gr::colour_map(7), hi);
  EXPECT_EQ(gr::parse_view("slice"), gr::View::kSlice);
  EXPECT_FALSE(gr::parse_view("sideways"));
  EXPECT_EQ(gr::parse_palette("red-blue"), gr::Palette::kRedBlue);
  // Red big, blue small, as the space-time and surface plots colour them (species 1 is big).
  const auto rb = gr::palette_colours(gr::Palette::kRedBlue);
  EXPECT_GT(rb[1].r, rb[1].b);
  EXPECT_GT(rb[0].b, rb[0].r);
}
