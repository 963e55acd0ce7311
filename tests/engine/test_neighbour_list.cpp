// The cell list + Verlet half list against an all-pairs search, for 1 to 3 threads and both
// instruction-set versions of the candidate search, capped and periodic drums.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "neighbour_list.hpp"

namespace grancyl::detail {
namespace {

constexpr double kD = 14.0, kL = 12.0, kSkin = 0.4, kDmax = 1.8;

Particles random_particles(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles p;
  for (std::size_t k = 0; k < n; ++k) {
    ParticleSpec s;
    const double r = (0.5 * kD - 1.0) * std::sqrt(u(rng)), phi = 2 * M_PI * u(rng);
    s.r = {r * std::cos(phi), r * std::sin(phi), kL * u(rng)};
    s.diameter = u(rng) < 0.2 ? kDmax : 1.0 + 0.1 * u(rng);
    p.push_back(s, static_cast<std::uint32_t>(k));
  }
  return p;
}

struct Built {
  std::vector<std::uint32_t> start, partner, rev_start, rev_pair;
};

Built build(Particles p, bool periodic, int threads, const char* isa) {
  ::setenv("GRANCYL_ISA", isa, 1);
  NeighbourList nl;
  nl.configure(kD, kL, periodic, kDmax + kSkin, kSkin);
  std::vector<std::uint32_t> perm, scratch_u32;
  std::vector<double> scratch;
  nl.sort_order(p, perm, threads);
  p.permute(perm, scratch, scratch_u32, threads);
  nl.build(p.x.data(), p.y.data(), p.z.data(), p.diameter.data(), p.size(), 1.0, threads);
  ::unsetenv("GRANCYL_ISA");
  return {nl.start, nl.partner, nl.rev_start, nl.rev_pair};
}

// Unordered pairs within the cutoff, by brute force over the sorted particles.
std::set<std::pair<std::uint32_t, std::uint32_t>> all_pairs(Particles p, bool periodic) {
  NeighbourList nl;
  nl.configure(kD, kL, periodic, kDmax + kSkin, kSkin);
  std::vector<std::uint32_t> perm, scratch_u32;
  std::vector<double> scratch;
  nl.sort_order(p, perm, 1);
  p.permute(perm, scratch, scratch_u32, 1);
  std::set<std::pair<std::uint32_t, std::uint32_t>> out;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    for (std::uint32_t j = i + 1; j < p.size(); ++j) {
      double dz = p.z[i] - p.z[j];
      if (periodic) dz -= kL * std::nearbyint(dz / kL);
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
      const double rc = 0.5 * (p.diameter[i] + p.diameter[j]) + kSkin;
      if (dx * dx + dy * dy + dz * dz < rc * rc) out.insert({i, j});
    }
  return out;
}

TEST(NeighbourList, HalfListAndReverseIndexMatchAllPairsForAnyThreadCount) {
  const Particles p = random_particles(1500, 11);
  for (bool periodic : {false, true}) {
    const auto expected = all_pairs(p, periodic);
    ASSERT_GT(expected.size(), 2000u);
    const Built ref = build(p, periodic, 1, "generic");
    // Each pair once, under either of its grains.
    std::set<std::pair<std::uint32_t, std::uint32_t>> got;
    for (std::uint32_t i = 0; i + 1 < ref.start.size(); ++i)
      for (std::uint32_t q = ref.start[i]; q < ref.start[i + 1]; ++q) {
        const std::uint32_t j = ref.partner[q];
        EXPECT_TRUE(got.insert({std::min(i, j), std::max(i, j)}).second) << "pair stored twice";
      }
    EXPECT_EQ(got, expected) << (periodic ? "periodic" : "capped");
    // Reverse index: every pair in which j is partner, in pair order.
    for (std::uint32_t j = 0; j + 1 < ref.rev_start.size(); ++j) {
      std::vector<std::uint32_t> want;
      for (std::uint32_t q = 0; q < ref.partner.size(); ++q)
        if (ref.partner[q] == j) want.push_back(q);
      const std::vector<std::uint32_t> have(ref.rev_pair.begin() + ref.rev_start[j],
                                            ref.rev_pair.begin() + ref.rev_start[j + 1]);
      ASSERT_EQ(have, want) << "partner " << j;
    }
    // Identical arrays for any thread count and either candidate search.
    for (const char* isa : {"generic", "avx512"})
      for (int threads : {1, 2, 3}) {
        const Built b = build(p, periodic, threads, isa);
        EXPECT_EQ(b.start, ref.start) << isa << " " << threads;
        EXPECT_EQ(b.partner, ref.partner) << isa << " " << threads;
        EXPECT_EQ(b.rev_start, ref.rev_start) << isa << " " << threads;
        EXPECT_EQ(b.rev_pair, ref.rev_pair) << isa << " " << threads;
      }
  }
}

}  // namespace
}  // namespace grancyl::detail
