// S_a, S_r, profiles and band counting on configurations whose values follow from the
// definitions (docs/observables.md).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "grancyl/observables.hpp"

using namespace grancyl;

namespace {

struct Config {
  std::vector<double> x, y, z, d;
  std::vector<std::uint8_t> s;
  double D = 30, L = 120, b = 1.8;
  void add(double xx, double yy, double zz, bool big) {
    x.push_back(xx);
    y.push_back(yy);
    z.push_back(zz);
    d.push_back(big ? b : 1.0);
    s.push_back(big ? 1 : 0);
  }
  ConfigView view() const { return {x, y, z, d, s, D, L, b}; }
};

// In every axial slice: nb bigs and ns smalls spread over the lower half disc.
Config layered(int slices, const std::vector<std::pair<int, int>>& per_slice) {
  Config c;
  c.L = 2.5 * slices;
  for (int q = 0; q < slices; ++q) {
    const auto [nb, ns] = per_slice[q % per_slice.size()];
    for (int k = 0; k < nb + ns; ++k) {
      const double a = std::numbers::pi * (k + 0.5) / (nb + ns);
      const double r = 5 + 8 * ((k * 7) % 11) / 11.0;
      c.add(r * std::cos(a + std::numbers::pi), r * std::sin(a + std::numbers::pi), 2.5 * q + 1.25,
            k < nb);
    }
  }
  return c;
}

}  // namespace

TEST(AxialSegregation, EvenMixIsZero) {
  // Mass balance b^3 n_b = n_s in every slice: S_a = 0 exactly. b = 2 gives b^3 = 8.
  Config c = layered(20, {{2, 16}});
  c.b = 2.0;
  EXPECT_NEAR(axial_segregation(c.view()), 0.0, 1e-12);
}

TEST(AxialSegregation, PerfectBandsIsOne) {
  // Alternating pure slices: |b^3 n_b - n_s| = b^3 n_b + n_s in every slice.
  Config c = layered(20, {{3, 0}, {0, 17}});
  EXPECT_NEAR(axial_segregation(c.view()), 1.0, 1e-12);
}

TEST(AxialSegregation, PartialValueFollowsDefinition) {
  // Slices alternate (1 big, 10 small) and (0 big, 10 small), b = 1.8.
  Config c = layered(10, {{1, 10}, {0, 10}});
  const double b3 = 1.8 * 1.8 * 1.8;
  const double num = 5 * std::abs(b3 - 10) + 5 * 10;
  const double den = 5 * (b3 + 10) + 5 * 10;
  EXPECT_NEAR(axial_segregation(c.view()), num / den, 1e-12);
}

TEST(RadialSegregation, PerfectCoreIsPositiveAndMixedIsZero) {
  Config core;
  // Smalls on a ring of radius 2, bigs on a ring of radius 8 (same centre).
  for (int k = 0; k < 100; ++k) {
    const double a = 2 * std::numbers::pi * k / 100;
    core.add(2 * std::cos(a), 2 * std::sin(a), 10, false);
    core.add(8 * std::cos(a), 8 * std::sin(a), 10, true);
  }
  // msd_s = 4, msd_b = 64, msd_all = (4 + 64) / 2 = 34: S_r = 60 / 34.
  EXPECT_NEAR(radial_segregation(core.view()), 60.0 / 34.0, 1e-12);
  Config inverted;
  for (int k = 0; k < 100; ++k) {
    const double a = 2 * std::numbers::pi * k / 100;
    inverted.add(8 * std::cos(a), 8 * std::sin(a), 10, false);
    inverted.add(2 * std::cos(a), 2 * std::sin(a), 10, true);
  }
  EXPECT_NEAR(radial_segregation(inverted.view()), -60.0 / 34.0, 1e-12);
  Config mixed;
  for (int k = 0; k < 100; ++k) {
    const double a = 2 * std::numbers::pi * k / 100;
    for (double r : {2.0, 8.0}) {
      mixed.add(r * std::cos(a), r * std::sin(a), 10, false);
      mixed.add(r * std::cos(a), r * std::sin(a), 12, true);
    }
  }
  EXPECT_NEAR(radial_segregation(mixed.view()), 0.0, 1e-12);
}

TEST(RadialSegregation, MeasuredFromEachSpeciesOwnCentre) {
  // Both species on radius-3 rings, the big ring shifted by (4, 2): no radial segregation.
  // Unequal counts (60 small, 20 big), so that measuring both from the common centre, 1/4 of
  // the way from the small ring's centre to the big one's, would not cancel: it gives
  // msd_b - msd_s = 20 (0.75^2 - 0.25^2) = 10, S_r = 10 / 12.75 (equal counts cancel there too).
  Config c;
  for (int k = 0; k < 60; ++k) {
    const double a = 2 * std::numbers::pi * k / 60;
    c.add(3 * std::cos(a), -8 + 3 * std::sin(a), 5, false);
  }
  for (int k = 0; k < 20; ++k) {
    const double a = 2 * std::numbers::pi * k / 20;
    c.add(4 + 3 * std::cos(a), -6 + 3 * std::sin(a), 5, true);
  }
  // Each msd = 9 about its own centre: (9 - 9) / msd_all = 0, a displaced species is no core.
  EXPECT_NEAR(radial_segregation(c.view()), 0.0, 1e-12);
}

TEST(AxialProfile, VolumeFractionPerSlice) {
  Config c = layered(4, {{1, 0}, {1, 2}, {0, 3}, {2, 2}});
  const auto prof = axial_profile(c.view());
  ASSERT_EQ(prof.size(), 4u);
  const double vb = 1.8 * 1.8 * 1.8;
  EXPECT_NEAR(prof[0], 1.0, 1e-12);
  EXPECT_NEAR(prof[1], vb / (vb + 2), 1e-12);
  EXPECT_NEAR(prof[2], 0.0, 1e-12);
  EXPECT_NEAR(prof[3], 2 * vb / (2 * vb + 2), 1e-12);
}

TEST(BandCount, FindsConstructedBands) {
  auto bands = [](int nbands, int slices) {
    std::vector<double> p(slices);
    for (int q = 0; q < slices; ++q) p[q] = (q * nbands / slices) % 2 ? 0.9 : 0.1;
    return p;
  };
  EXPECT_EQ(count_bands(bands(2, 48)), 2);
  EXPECT_EQ(count_bands(bands(6, 48)), 6);
  EXPECT_EQ(count_bands(bands(12, 96)), 12);
  // A well-mixed profile with small noise: no bands.
  std::vector<double> mixed(48);
  for (int q = 0; q < 48; ++q) mixed[q] = 0.5 + 0.05 * std::sin(1.7 * q);
  EXPECT_EQ(count_bands(mixed), 0);
  // A single-slice spike is too narrow to be a band and is absorbed.
  auto spiky = bands(2, 48);
  spiky[5] = 0.95;
  EXPECT_EQ(count_bands(spiky), 2);
}

TEST(BandCount, PeriodicDrumCountsARingOfSlices) {
  // Six equal bands of 8 slices, turned by 4 slices: at the end caps the band cut by z = 0
  // counts twice (7), round a periodic drum's ring once (6).
  std::vector<double> p(48);
  for (int q = 0; q < 48; ++q) p[q] = ((q + 4) / 8) % 2 ? 0.9 : 0.1;
  EXPECT_EQ(count_bands(p), 7);
  EXPECT_EQ(count_bands(p, 2, kBandThreshold, AxialEnds::periodic), 6);
  // Unturned, the seam falls between two bands: both readings give 6.
  for (int q = 0; q < 48; ++q) p[q] = (q / 8) % 2 ? 0.9 : 0.1;
  EXPECT_EQ(count_bands(p, 2, kBandThreshold, AxialEnds::periodic), 6);
  // A one-slice spike on the seam (slice 47, next to slice 0) is absorbed into the band
  // around it; neutral slices take the nearest class across the seam.
  std::vector<double> r(48, 0.5);
  for (int q = 0; q < 12; ++q) r[q] = 0.9;    // big-rich 0..11
  for (int q = 12; q < 20; ++q) r[q] = 0.52;  // neutral
  for (int q = 20; q < 40; ++q) r[q] = 0.1;   // small-rich 20..39
  for (int q = 40; q < 48; ++q) r[q] = 0.88;  // big-rich 40..47, joined to 0..11
  r[47] = 0.1;
  EXPECT_EQ(count_bands(r), 3);
  EXPECT_EQ(count_bands(r, 2, kBandThreshold, AxialEnds::periodic), 2);
  // Departures that all lean the same way are no bands, round the ring or between end caps
  // (small-rich slices at both caps of a mixed drum, as in run E on the lattice wall).
  std::vector<double> one(48, 0.5);
  one[10] = one[11] = 0.9;
  EXPECT_EQ(count_bands(one, 2, kBandThreshold, AxialEnds::periodic), 0);
  EXPECT_EQ(count_bands(one), 0);
  std::vector<double> caps(48, 0.5);
  caps[0] = caps[47] = 0.28;
  EXPECT_EQ(count_bands(caps), 0);
  EXPECT_EQ(count_bands(std::vector<double>(48, 0.5), 2, kBandThreshold, AxialEnds::periodic), 0);
}

TEST(SurfaceFit, RecoversTiltedSurface) {
  // A tilted bed: fill the disc below y = 0.5 x - 2 with a dense grid of grains.
  Config c;
  for (double z = 0.5; z < 20; z += 1.0)
    for (double x = -14.5; x <= 14.5; x += 0.5)
      for (double y = -14.5; y <= 14.5; y += 0.5)
        if (x * x + y * y < 14 * 14 && y <= 0.5 * x - 2) c.add(x, y, z, false);
  c.L = 20;
  const auto fit = fit_free_surface(c.view(), 1.0);
  ASSERT_TRUE(fit.valid);
  EXPECT_NEAR(fit.slope, 0.5, 0.03);
  EXPECT_NEAR(fit.intercept, -2.0, 0.4);
  // Radial profile: a big layer on top of small ones shows big fraction 1 near the surface.
  for (auto& s : c.s) s = 0;
  for (std::size_t i = 0; i < c.x.size(); ++i)
    if (c.y[i] > 0.5 * c.x[i] - 4) c.s[i] = 1;
  const auto prof = radial_profile(c.view(), 1.0);
  EXPECT_NEAR(prof[0], 1.0, 1e-12);
  EXPECT_NEAR(prof[5], 0.0, 1e-12);
}

TEST(AxialSegregation, OneSpeciesAloneIsZero) {
  // Nothing to segregate: 0, as S_r gives (Eq. 6 read literally would give 1).
  for (const int nb : {0, 5}) {
    Config c = layered(8, {{nb, nb ? 0 : 5}});
    EXPECT_EQ(axial_segregation(c.view()), 0.0) << "bigs per slice " << nb;
    EXPECT_EQ(radial_segregation(c.view()), 0.0) << "bigs per slice " << nb;
  }
}

TEST(RadialProfile, SurfaceGrainsAboveTheFittedLineAreTheTopBins) {
  // Flat bed, top layer alternating by column: a small grain at y = +0.5, a big one at -0.5.
  // The fitted line is y = 0, so the top bin (depth 0-1) holds one of each per column pair,
  // a big volume fraction of b^3 / (1 + b^3); the small grains above the line belong to it.
  // Below y = -1.5 smalls fill the disc; one small grain in flight at y = 6 must not count.
  Config c;
  c.L = 20;
  for (double z = 1.25; z < c.L; z += 2.5) {
    for (int k = 0; k < 30; ++k) {
      const double x = -14.5 + k;
      if (std::abs(x) > 12) continue;
      c.add(x, k % 2 ? -0.5 : 0.5, z, k % 2 == 1);
      for (double y = -1.5; x * x + y * y < 14 * 14; y -= 1.0) c.add(x, y, z, false);
    }
  }
  c.add(0.5, 6.0, 1.25, false);
  const auto fit = fit_free_surface(c.view());
  ASSERT_TRUE(fit.valid);
  ASSERT_NEAR(fit.intercept, 0.0, 0.05);
  ASSERT_LT(std::abs(fit.slope) * 12, 0.4);  // every top grain stays within its bin
  const auto prof = radial_profile(c.view(), 1.0);
  const double b3 = c.b * c.b * c.b;
  EXPECT_NEAR(prof[0], b3 / (1 + b3), 1e-12);
  EXPECT_NEAR(prof[1], 0.0, 1e-12);
}

TEST(SurfaceProfile, BuriedGrainsOfOneSpeciesAreNotItsSurface) {
  // A flat bed topped at y = 0: the first half of the slices all small, the second half big
  // down to y = -5 with small grains below (a small core under a big band). Each species'
  // surface is y = 0; the small grains' top in the big band (y = -5) is not surface.
  Config c;
  c.L = 120;
  for (int q = 0; q < 48; ++q) {
    for (double x = -12.5; x <= 12.5; x += 1.0) {
      for (double y = 0; x * x + y * y < 14 * 14; y -= 1.0)
        c.add(x, y, 2.5 * q + 1.25, q >= 24 && y > -5);
    }
  }
  // A big grain in flight, 3 above the bed in one cell of the small half, is not that cell's
  // surface: it must neither count as big surface nor blank the small grains' surface there.
  c.add(0.5, 3.0, 1.25, true);
  const auto prof = surface_profile(c.view(), 1.0, 2.5);
  int checked = 0;
  for (std::size_t k = 0; k < prof.x.size(); ++k) {
    if (std::abs(prof.x[k]) > 12) continue;
    EXPECT_NEAR(prof.small[k], 0.0, 1e-12) << "x = " << prof.x[k];
    EXPECT_NEAR(prof.big[k], 0.0, 1e-12) << "x = " << prof.x[k];
    ++checked;
  }
  EXPECT_EQ(checked, 24);
}
