// The particle-pair kernel itself (engine/src/pair_kernel_body.hpp and its AVX-512 twin), called
// on hand-made blocks of pairs: every one of its 16 specialisations, on every instruction set
// this CPU runs, against Eqs. (1)-(5) worked by hand for one pair. The whole-drum tests
// (ReferenceKernel in test_reference_kernel.cpp) start at t = 0, where the slip history is
// only one step old: no history carried from earlier steps, which these tests give the pair.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "pair_kernel.hpp"

namespace gd = grancyl::detail;

namespace {

constexpr int kFriction = 8, kHistory = 4, kTable = 2, kPeriodic = 1;

struct Grain {
  double x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0, wx = 0, wy = 0, wz = 0, d = 1;
  int species = 0;
};

// One block: grains, pairs (owner, partner) with their slip history, and the coefficients.
struct Block {
  std::vector<Grain> grains;
  std::vector<std::uint32_t> owner, partner;
  std::vector<double> hux, huy, huz;
  double k_n = 1000, gamma_n = 0, k_g = 500, u_reset = 0.1, dt = 0.005, period = 0;
  double gamma_s[4] = {2, 2, 2, 10}, mu[4] = {0.1, 0.1, 0.1, 0.5};

  void add_pair(std::uint32_t i, std::uint32_t j, double ux = 0, double uy = 0, double uz = 0) {
    owner.push_back(i);
    partner.push_back(j);
    hux.push_back(ux);
    huy.push_back(uy);
    huz.push_back(uz);
  }
};

struct Result {
  std::vector<double> fx, fy, fz, wx, wy, wz, ux, uy, uz;
  double worst = 0;
};

// Runs `kernel` over the whole block, packing the per-grain records for kernels that read them.
Result run(const gd::PairKernel& kernel, const Block& b) {
  const std::size_t n = b.grains.size(), m = b.owner.size();
  std::vector<double> x(n), y(n), z(n), vx(n), vy(n), vz(n), wx(n), wy(n), wz(n), d(n);
  std::vector<std::int32_t> sp(n);
  std::vector<double> rec_store(gd::kRecordDoubles * n + 8);
  double* rec = rec_store.data();
  while (reinterpret_cast<std::uintptr_t>(rec) % 64 != 0) ++rec;
  for (std::size_t k = 0; k < n; ++k) {
    const Grain& g = b.grains[k];
    x[k] = g.x, y[k] = g.y, z[k] = g.z, vx[k] = g.vx, vy[k] = g.vy, vz[k] = g.vz;
    wx[k] = g.wx, wy[k] = g.wy, wz[k] = g.wz, d[k] = g.d, sp[k] = g.species;
    const double r[gd::kRecordDoubles] = {g.x,  g.y,  g.z,  g.d,
                                          g.vx, g.vy, g.vz, static_cast<double>(g.species),
                                          g.wx, g.wy, g.wz, 0.0};
    std::memcpy(rec + gd::kRecordDoubles * k, r, sizeof r);
  }
  Result out;
  for (auto* v : {&out.fx, &out.fy, &out.fz, &out.wx, &out.wy, &out.wz}) v->assign(m, NAN);
  out.ux = b.hux;
  out.uy = b.huy;
  out.uz = b.huz;
  gd::PairKernelArgs a{};
  a.x = x.data(), a.y = y.data(), a.z = z.data();
  a.vx = vx.data(), a.vy = vy.data(), a.vz = vz.data();
  a.wx = wx.data(), a.wy = wy.data(), a.wz = wz.data(), a.d = d.data();
  a.species = sp.data();
  a.rec = kernel.packed ? rec : nullptr;
  a.owner = b.owner.data(), a.partner = b.partner.data();
  a.pfx = out.fx.data(), a.pfy = out.fy.data(), a.pfz = out.fz.data();
  a.pwx = out.wx.data(), a.pwy = out.wy.data(), a.pwz = out.wz.data();
  a.hux = out.ux.data(), a.huy = out.uy.data(), a.huz = out.uz.data();
  a.k_n = b.k_n, a.gamma_n = b.gamma_n, a.k_g = b.k_g, a.u_reset2 = b.u_reset * b.u_reset;
  a.dt = b.dt, a.half_grow = 0.5, a.period = b.period;
  a.inv_period = b.period > 0 ? 1.0 / b.period : 0.0;
  a.blow_up = 0.5;
  for (int k = 0; k < 4; ++k) a.gamma_s[k] = b.gamma_s[k], a.mu[k] = b.mu[k];
  out.worst = kernel.fn(a, 0, m);
  return out;
}

struct Isa {
  std::string name;
  gd::PairKernel (*make)(int);
};

// The instruction sets this CPU can run (calling the others would fault).
std::vector<Isa> runnable_isas() {
  __builtin_cpu_init();
  std::vector<Isa> isas{{"generic", gd::pair_kernel_generic}};
  if (__builtin_cpu_supports("avx2")) isas.push_back({"avx2", gd::pair_kernel_avx2});
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512vl"))
    isas.push_back({"avx512", gd::pair_kernel_avx512});
  return isas;
}

std::string label(const Isa& isa, int features) {
  return isa.name + " features " + std::to_string(features);
}

// Grain i at x = 0.95, j at the origin, both d = 1: r_hat = +x, overlap 0.05, so with
// gamma_n = 0 the normal force is k_n 0.05 = 50 and mu |f_n| = 5 for the small-small mu 0.1.
// i moves at `slip` along +y: v_s = (0, slip, 0).
Block one_pair(double slip, double hist_y, int ci = 0, int cj = 0) {
  Block b;
  Grain i, j;
  i.x = 0.95;
  i.vy = slip;
  i.species = ci;
  j.species = cj;
  b.grains = {i, j};
  b.add_pair(0, 1, 0, hist_y, 0);
  return b;
}

}  // namespace

// Eq. (5): the accumulated slip u = u_prev + v_s dt is reset to zero once |u| > 0.1, and then
// gives no force; below that it gives f_g = -k_g u, capped at mu |f_n|. Checked with friction
// (Eq. 3) off so that the tangential force is f_g alone.
TEST(PairKernel, SlipHistoryIsResetPastUResetAndCappedAtMuFn) {
  for (const Isa& isa : runnable_isas())
    for (int f = 0; f < 16; ++f) {
      if (!(f & kHistory) || (f & kFriction)) continue;
      const auto kernel = isa.make(f);
      // u_prev 0.0996 + 0.1 x 0.005 = 0.1001 > 0.1: reset, no restoring force.
      Result r = run(kernel, one_pair(0.1, 0.0996));
      EXPECT_EQ(r.uy[0], 0.0) << label(isa, f);
      EXPECT_EQ(r.fy[0], 0.0) << label(isa, f);
      EXPECT_NEAR(r.fx[0], 50.0, 1e-12) << label(isa, f);
      // u = 0.0994 + 0.0005 = 0.0999: kept.
      r = run(kernel, one_pair(0.1, 0.0994));
      EXPECT_NEAR(r.uy[0], 0.0999, 1e-15) << label(isa, f);
      // u = 0.0505: k_g |u| = 25.25 is capped at mu |f_n| = 5, against the slip.
      r = run(kernel, one_pair(0.1, 0.05));
      EXPECT_NEAR(r.uy[0], 0.0505, 1e-15) << label(isa, f);
      EXPECT_NEAR(r.fy[0], -5.0, 1e-12) << label(isa, f);
      // The pair's torque term w = r_ij x f_t / (d_i + d_j) = (0.95, 0, 0) x (0, -5, 0) / 2.
      EXPECT_NEAR(r.wz[0], -0.95 * 5.0 / 2.0, 1e-12) << label(isa, f);
      // Under the cap: k_g = 50 gives 50 x 0.0505 = 2.525.
      Block soft = one_pair(0.1, 0.05);
      soft.k_g = 50;
      r = run(kernel, soft);
      EXPECT_NEAR(r.fy[0], -2.525, 1e-12) << label(isa, f);
      // Apart, the pair forgets its history and feels nothing.
      Block apart = one_pair(0.1, 0.05);
      apart.grains[0].x = 1.05;
      r = run(kernel, apart);
      EXPECT_EQ(r.uy[0], 0.0) << label(isa, f);
      EXPECT_EQ(r.fx[0], 0.0) << label(isa, f);
      EXPECT_EQ(r.fy[0], 0.0) << label(isa, f);
    }
}

// The default law, Eqs. (3) and (5) together: f_t = f_s + f_g, each capped at mu |f_n| on its
// own (so up to 2 mu |f_n| in all), and a reset that drops f_g but keeps f_s; also at a u_reset
// other than the paper's 0.1. f_n = 50, mu |f_n| = 5, gamma_s = 2 (small-small).
TEST(PairKernel, FrictionAndGrownSlipTogetherEachCappedAtMuFn) {
  for (const Isa& isa : runnable_isas())
    for (int f = 0; f < 16; ++f) {
      if (!(f & kHistory) || !(f & kFriction)) continue;
      const auto kernel = isa.make(f);
      // slip 1: f_s = 2; u = 0.05 + 0.005 = 0.055, k_g |u| = 27.5 capped at 5.
      Result r = run(kernel, one_pair(1.0, 0.05));
      EXPECT_NEAR(r.fy[0], -7.0, 1e-12) << label(isa, f);
      EXPECT_NEAR(r.uy[0], 0.055, 1e-15) << label(isa, f);
      // slip 4: f_s = min(8, 5) = 5 and f_g = 5: twice mu |f_n|.
      r = run(kernel, one_pair(4.0, 0.05));
      EXPECT_NEAR(r.fy[0], -10.0, 1e-12) << label(isa, f);
      // u = 0.0996 + 0.005 > 0.1: reset; f_s = 2 stays.
      r = run(kernel, one_pair(1.0, 0.0996));
      EXPECT_EQ(r.uy[0], 0.0) << label(isa, f);
      EXPECT_NEAR(r.fy[0], -2.0, 1e-12) << label(isa, f);
      EXPECT_NEAR(r.fx[0], 50.0, 1e-12) << label(isa, f);
      // u_reset 0.03: u = 0.028 + 0.005 = 0.033 is reset, 0.020 + 0.005 = 0.025 is kept.
      Block low = one_pair(1.0, 0.028);
      low.u_reset = 0.03;
      r = run(kernel, low);
      EXPECT_EQ(r.uy[0], 0.0) << label(isa, f);
      EXPECT_NEAR(r.fy[0], -2.0, 1e-12) << label(isa, f);
      low = one_pair(1.0, 0.020);
      low.u_reset = 0.03;
      r = run(kernel, low);
      EXPECT_NEAR(r.uy[0], 0.025, 1e-15) << label(isa, f);
      EXPECT_NEAR(r.fy[0], -7.0, 1e-12) << label(isa, f);
    }
}

// Eq. (3) with the species table: small-small, small-big (either order) and big-big pairs each
// take their own gamma_s and mu. Values chosen all different, so a pair given another pair's
// coefficients is seen: slow slip 0.1 is below every cap (f_s = gamma_s |v_s|), fast slip 10 is
// above every cap (f_s = mu |f_n|, f_n = 50).
TEST(PairKernel, EachSpeciesPairTakesItsOwnFrictionCoefficients) {
  const double gamma_s[4] = {1, 4, 4, 10}, mu[4] = {0.05, 0.2, 0.2, 0.5};
  for (const Isa& isa : runnable_isas())
    for (int f = 0; f < 16; ++f) {
      if (!(f & kFriction) || (f & kHistory)) continue;
      const auto kernel = isa.make(f);
      for (int ci = 0; ci < 2; ++ci)
        for (int cj = 0; cj < 2; ++cj) {
          // Without the table every pair is small-small.
          const int type = (f & kTable) ? ci + cj : 0;
          const double gs = gamma_s[type == 2 ? 3 : type], m = mu[type == 2 ? 3 : type];
          for (double slip : {0.1, 10.0}) {
            Block b = one_pair(slip, 0, ci, cj);
            std::memcpy(b.gamma_s, gamma_s, sizeof gamma_s);
            std::memcpy(b.mu, mu, sizeof mu);
            const Result r = run(kernel, b);
            const double expect = std::min(gs * slip, m * 50.0);
            EXPECT_NEAR(r.fy[0], -expect, 1e-12 * expect)
                << label(isa, f) << " species " << ci << cj << " slip " << slip;
            EXPECT_NEAR(r.fx[0], 50.0, 1e-12) << label(isa, f);
          }
        }
    }
}

// Normal damping, Eq. (2): f_n = k_n (d_ij - r_ij) - gamma_n (r_hat . v_ij).
TEST(PairKernel, NormalForceIsSpringPlusDashpot) {
  for (const Isa& isa : runnable_isas())
    for (int f = 0; f < 16; ++f) {
      Block b = one_pair(0, 0);
      b.gamma_n = 5;
      b.grains[0].vx = -0.4;  // approaching at 0.4
      const Result r = run(isa.make(f), b);
      EXPECT_NEAR(r.fx[0], 1000 * 0.05 + 5 * 0.4, 1e-12) << label(isa, f);
      EXPECT_EQ(r.fy[0], 0.0) << label(isa, f);
      EXPECT_EQ(r.fz[0], 0.0) << label(isa, f);
    }
}

// Across the periodic seam: grains at z = 0.3 and z = L - 0.3 are 0.6 apart through it, and
// feel the force of two grains 0.6 apart (k_n 0.4 = 400, from the one at z = 0.3 towards +z).
TEST(PairKernel, PeriodicPairsMeetAcrossTheSeam) {
  for (const Isa& isa : runnable_isas())
    for (int f = 0; f < 16; ++f) {
      if (!(f & kPeriodic)) continue;
      Block b;
      Grain i, j;
      i.z = 0.3;
      j.z = 9.7;
      b.grains = {i, j};
      b.add_pair(0, 1);
      b.period = 10;
      const Result r = run(isa.make(f), b);
      EXPECT_NEAR(r.fz[0], 400.0, 1e-9) << label(isa, f);
      EXPECT_NEAR(r.fx[0], 0.0, 1e-12) << label(isa, f);
      // Without the seam (the kernel for capped drums), the same pair is 9.4 apart: no force.
      const Result capped = run(isa.make(f & ~kPeriodic), b);
      EXPECT_EQ(capped.fz[0], 0.0) << label(isa, f & ~kPeriodic);
    }
}

// Every instruction set gives the same bits as the baseline, for every specialisation, on a
// block of mixed pairs: in and out of contact, both species, histories near the reset, and a
// pair count that leaves a partial vector at the end. (On a CPU without AVX-512 only the
// baseline and AVX2 are compared; the test says so.)
TEST(PairKernel, EveryInstructionSetGivesTheBaselineBits) {
  Block b;
  std::uint64_t h = 12345;
  auto rnd = [&h] {
    h = h * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(h >> 11) * 0x1.0p-53;
  };
  for (int k = 0; k < 40; ++k) {
    Grain g;
    g.x = 3 * rnd(), g.y = 3 * rnd(), g.z = 3 * rnd();
    g.vx = rnd() - 0.5, g.vy = rnd() - 0.5, g.vz = rnd() - 0.5;
    g.wx = 4 * rnd() - 2, g.wy = 4 * rnd() - 2, g.wz = 4 * rnd() - 2;
    g.d = 0.9 + 0.9 * rnd();
    g.species = rnd() < 0.4;
    b.grains.push_back(g);
  }
  for (std::uint32_t i = 0; i < 40; ++i)
    for (std::uint32_t j = i + 1; j < 40 && b.owner.size() < 37; j += 7)
      b.add_pair(i, j, 0.06 * rnd(), 0.06 * rnd(), 0.06 * rnd());
  b.gamma_n = 5;
  b.gamma_s[1] = b.gamma_s[2] = 4;
  b.mu[1] = b.mu[2] = 0.3;
  b.period = 3.0;
  const auto isas = runnable_isas();
  if (isas.size() < 3)
    std::printf("[ note ] this CPU lacks AVX-512: compared %zu sets\n", isas.size());
  int in_contact = 0;
  for (int f = 0; f < 16; ++f) {
    const Result base = run(isas[0].make(f), b);
    for (double fx : base.fx) in_contact += fx != 0.0;
    for (std::size_t k = 1; k < isas.size(); ++k) {
      const Result r = run(isas[k].make(f), b);
      for (const auto& [p, q] : {std::pair{&base.fx, &r.fx},
                                 {&base.fy, &r.fy},
                                 {&base.fz, &r.fz},
                                 {&base.wx, &r.wx},
                                 {&base.wy, &r.wy},
                                 {&base.wz, &r.wz},
                                 {&base.ux, &r.ux},
                                 {&base.uy, &r.uy},
                                 {&base.uz, &r.uz}})
        EXPECT_EQ(std::memcmp(p->data(), q->data(), p->size() * sizeof(double)), 0)
            << label(isas[k], f);
      EXPECT_EQ(std::memcmp(&base.worst, &r.worst, sizeof(double)), 0) << label(isas[k], f);
    }
  }
  EXPECT_GT(in_contact, 16 * 5);  // the block really has contacts to compare
}
