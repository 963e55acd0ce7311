// The engine's forces and torques at t = 0 against an independent all-pairs computation written
// from the paper's Eqs. (1)-(5), for a dense, randomly perturbed, spinning pack that touches the
// wall and the caps of a turning drum: at the paper's coefficients, and at other values of
// every coefficient with the drum turning the other way, in a periodic drum across its seam, and
// with the contact law's switches off. Between them the cases run every specialisation of the
// image wall and three of the pair kernel's (friction, history and species table; friction
// alone, periodic; history and table: test_pair_kernel.cpp runs all sixteen on single pairs),
// so a coefficient read from the wrong table, a hard-coded default or a term left out shows.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "grancyl/simulation.hpp"
#include "sim_helpers.hpp"

using namespace grancyl;
using grancyl::testing::particle_scene;

namespace {

using V = std::array<double, 3>;
V sub(V a, V b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
V add(V a, V b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
V mul(double s, V a) {
  return {s * a[0], s * a[1], s * a[2]};
}
double dot3(V a, V b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
V crs(V a, V b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// One contact type's coefficients as the scene's documented switches leave them.
struct Law {
  double k_n, gamma_n, gamma_s, mu, k_g, u_reset;
};
Law pair_law(const ForceParams& f, int a, int b) {
  return {
      f.k_n,      f.normal_damping ? f.gamma_n : 0.0, f.sliding_friction ? f.gamma_s[a][b] : 0.0,
      f.mu[a][b], f.tangential_spring ? f.k_g : 0.0,  f.u_reset};
}
Law wall_law(const ForceParams& f, int a) {
  const bool t = f.wall_friction;  // the wall's tangential terms
  return {f.k_n,
          f.normal_damping ? f.gamma_n : 0.0,
          t && f.sliding_friction ? f.gamma_s_wall[a] : 0.0,
          t ? f.mu_wall[a] : 0.0,
          t && f.tangential_spring ? f.k_g_wall : 0.0,
          f.u_reset};
}

struct RefContact {
  V f_i, ft;
  bool reset = false;  // |u| passed u_reset at this first update
};
// One contact at t = 0: u starts at zero, so after its first update u = v_s dt.
RefContact ref_contact(V rij, double dij, V vij, V wbar, const Law& c, double dt) {
  const double r = std::sqrt(dot3(rij, rij));
  const V n = mul(1 / r, rij);
  const V fn = mul(c.k_n * (dij - r) - c.gamma_n * dot3(n, vij), n);  // Eqs. (1), (2)
  const V vs = sub(sub(vij, mul(dot3(n, vij), n)), crs(wbar, rij));   // Eq. (4)
  const double vsm = std::sqrt(dot3(vs, vs)), fnm = std::sqrt(dot3(fn, fn));
  V fs{0, 0, 0};  // Eq. (3)
  if (vsm > 0) fs = mul(-std::min(c.gamma_s * vsm, c.mu * fnm) / vsm, vs);
  const V u = mul(dt, vs);  // Eq. (5)
  RefContact out;
  V fg{0, 0, 0};
  if (std::sqrt(dot3(u, u)) > c.u_reset) {
    out.reset = true;
  } else {
    fg = mul(-c.k_g, u);
    const double fgm = std::sqrt(dot3(fg, fg));
    if (fgm > c.mu * fnm) fg = mul(c.mu * fnm / fgm, fg);
  }
  out.ft = add(fs, fg);
  out.f_i = add(fn, out.ft);
  return out;
}

// Lattice positions of a 500-grain fill of a D = 12, L = 10 drum, each moved by up to 0.1 per
// axis (and 0.15 down, to press the bed on the wall), with random velocities and spins.
std::vector<ParticleSpec> perturbed_pack(bool periodic, double b) {
  Scene s = default_scene();
  s.drum.diameter = 12;
  s.drum.length = 10;
  s.drum.periodic = periodic;
  s.fill.n = 500;
  s.fill.b = b;
  Simulation lattice(s);
  std::uint64_t h = 99;
  auto rnd = [&h] {
    h = h * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(h >> 11) * 0x1.0p-53 - 0.5;
  };
  std::vector<ParticleSpec> ps;
  const auto& lp = lattice.particles();
  for (std::size_t k = 0; k < lp.size(); ++k) {
    ParticleSpec q;
    q.r = {lp.x[k] + 0.2 * rnd(), lp.y[k] + 0.2 * rnd() - 0.15, lp.z[k] + 0.2 * rnd()};
    if (periodic) q.r[2] -= s.drum.length * std::floor(q.r[2] / s.drum.length);
    q.v = {rnd(), rnd(), rnd()};
    q.w = {3 * rnd(), 3 * rnd(), 3 * rnd()};
    q.diameter = lp.diameter[k];
    q.species = static_cast<Species>(lp.species[k]);
    ps.push_back(q);
  }
  return ps;
}

struct Counts {
  int contacts = 0, seam = 0, resets = 0, wall = 0, wall_resets = 0, caps = 0;
};

// Builds the engine on `sp` (its forces at t = 0 are evaluated on construction) and compares
// every particle's force and torque with the all-pairs sums. Returns what the reference met.
Counts expect_engine_matches_all_pairs(const Scene& sp) {
  Simulation sim(sp);
  const std::vector<ParticleSpec>& ps = sp.fill.particles;
  const ForceParams& f = sp.force;
  const double R = sp.drum.diameter / 2, L = sp.drum.length, W = sp.drum.omega;
  const std::size_t n = ps.size();
  std::vector<V> F(n, V{0, 0, 0}), T(n, V{0, 0, 0});
  Counts c;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      V rij = sub(ps[i].r, ps[j].r);
      const bool across = sp.drum.periodic && std::abs(rij[2]) > L / 2;
      if (across) rij[2] -= L * std::round(rij[2] / L);  // minimum image along the axis
      const double dij = 0.5 * (ps[i].diameter + ps[j].diameter);
      if (dot3(rij, rij) >= dij * dij) continue;
      ++c.contacts;
      c.seam += across ? 1 : 0;
      const double di = ps[i].diameter, dj = ps[j].diameter;
      const V wbar = mul(1 / (di + dj), add(mul(di, ps[i].w), mul(dj, ps[j].w)));  // Eq. (4)
      const auto k = ref_contact(rij, dij, sub(ps[i].v, ps[j].v), wbar,
                                 pair_law(f, ps[i].species, ps[j].species), sp.dt);
      c.resets += k.reset ? 1 : 0;
      F[i] = add(F[i], k.f_i);
      F[j] = sub(F[j], k.f_i);
      // The contact point divides r_ij in the ratio d_i : d_j.
      T[i] = add(T[i], crs(mul(-di / (di + dj), rij), k.ft));
      T[j] = add(T[j], crs(mul(dj / (di + dj), rij), mul(-1, k.ft)));
    }
  for (std::size_t i = 0; i < n; ++i) {
    const double di = ps[i].diameter;
    const double rho = std::hypot(ps[i].r[0], ps[i].r[1]);
    if (R - rho < di) {  // the wall: an image grain on its surface, turning with it
      ++c.wall;
      const V rhat{ps[i].r[0] / rho, ps[i].r[1] / rho, 0};
      const V image{R * rhat[0], R * rhat[1], ps[i].r[2]};
      const V vwall = crs(V{0, 0, W}, image);
      const V wbar = mul(0.5, add(ps[i].w, V{0, 0, W}));
      const auto k = ref_contact(sub(ps[i].r, image), di, sub(ps[i].v, vwall), wbar,
                                 wall_law(f, ps[i].species), sp.dt);
      c.wall_resets += k.reset ? 1 : 0;
      F[i] = add(F[i], k.f_i);
      T[i] = add(T[i], crs(mul(-0.5, sub(ps[i].r, image)), k.ft));
    }
    if (sp.drum.periodic) continue;
    const Law cap = wall_law(f, ps[i].species);  // smooth: f_v and f_d only
    const double z = ps[i].r[2];
    if (z < di) {
      ++c.caps;
      F[i][2] += cap.k_n * (di - z) - cap.gamma_n * ps[i].v[2];
    }
    if (L - z < di) {
      ++c.caps;
      F[i][2] -= cap.k_n * (di - (L - z)) + cap.gamma_n * ps[i].v[2];
    }
  }
  const auto& p = sim.particles();
  double scale = 0;
  for (std::size_t i = 0; i < n; ++i) scale = std::max(scale, std::sqrt(dot3(F[i], F[i])));
  // The engine sums the same terms in another order: rounding, relative to the largest force.
  const double tol = 1e-11 * scale;
  int wrong = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = p.id[k];
    const V fe{p.fx[k], p.fy[k], p.fz[k]}, te{p.tx[k], p.ty[k], p.tz[k]};
    for (int a = 0; a < 3; ++a)
      if (!(std::abs(fe[a] - F[i][a]) <= tol && std::abs(te[a] - T[i][a]) <= tol) && ++wrong <= 5)
        ADD_FAILURE() << "particle " << i << " axis " << a << ": force " << fe[a] << " (reference "
                      << F[i][a] << "), torque " << te[a] << " (reference " << T[i][a] << ")";
  }
  EXPECT_EQ(wrong, 0) << "force or torque components beyond " << tol;
  EXPECT_GT(c.contacts, 500);
  EXPECT_GT(c.wall, 10);
  return c;
}

Scene pack_scene(bool periodic, double b = 1.8) {
  Scene sp = particle_scene(perturbed_pack(periodic, b), 12, 10);
  sp.drum.periodic = periodic;
  sp.drum.omega = 0.3;
  sp.gravity = 5;
  return sp;
}

}  // namespace

TEST(ReferenceKernel, CellListForcesMatchAllPairs) {
  const Counts c = expect_engine_matches_all_pairs(pack_scene(false));
  EXPECT_GT(c.caps, 10);
}

// Every coefficient away from its default and from the others (so that reading the pair table
// for the wall, gamma_s_ss for gamma_s_sb, k_g for k_g_wall or a hard-coded k_n, gamma_n or
// u_reset gives other forces), the drum turning the other way (Omega < 0), and u_reset small
// enough that part of the contacts pass it at their first update.
TEST(ReferenceKernel, OtherCoefficientsAndAReversedDrumMatchAllPairs) {
  Scene sp = pack_scene(false);
  sp.drum.omega = -0.15;
  sp.gravity = 9;
  ForceParams& f = sp.force;
  f.k_n = 3000;
  f.gamma_n = 12;
  f.gamma_s = {{{1.0, 4.0}, {4.0, 10.0}}};
  f.mu = {{{0.1, 0.3}, {0.3, 0.5}}};
  f.gamma_s_wall = {{7.0, 3.0}};
  f.mu_wall = {{0.25, 0.45}};
  f.k_g = 200;
  f.k_g_wall = 700;
  f.u_reset = 0.006;
  const Counts c = expect_engine_matches_all_pairs(sp);
  EXPECT_GT(c.caps, 10);
  EXPECT_GT(c.resets, 50) << "too few contacts pass u_reset to test the reset";
  EXPECT_GT(c.contacts - c.resets, 50) << "too few contacts keep their slip";
  EXPECT_GT(c.wall - c.wall_resets, 10) << "too few wall contacts keep their slip";
}

// Axially periodic (no caps; pairs across the seam by minimum image), no tangential spring
// between grains (the kernel without history) but one at the wall (k_g_wall > 0 with k_g = 0,
// as M-kgwall), one friction coefficient for every species pair (the kernel without the
// species table), b = 1.4.
TEST(ReferenceKernel, PeriodicDrumWithTheWallsSpringOnlyMatchesAllPairsAcrossTheSeam) {
  Scene sp = pack_scene(true, 1.4);
  ForceParams& f = sp.force;
  f.k_g = 0;
  f.k_g_wall = 300;
  f.gamma_s = {{{3.0, 3.0}, {3.0, 3.0}}};
  f.mu = {{{0.2, 0.2}, {0.2, 0.2}}};
  const Counts c = expect_engine_matches_all_pairs(sp);
  EXPECT_GT(c.seam, 10) << "too few contacts across the seam";
}

// The pairs' spring without the wall's (k_g_wall = 0): the wall's f_s alone.
TEST(ReferenceKernel, AWallWithoutItsSpringMatchesAllPairs) {
  Scene sp = pack_scene(false);
  sp.force.k_g_wall = 0;
  const Counts c = expect_engine_matches_all_pairs(sp);
  EXPECT_GT(c.caps, 10);
}

// The switches: springs without sliding friction or normal damping, at the wall too (the
// wall's spring alone).
TEST(ReferenceKernel, SpringsWithoutSlidingFrictionOrDampingMatchAllPairs) {
  Scene sp = pack_scene(false);
  ForceParams& f = sp.force;
  f.sliding_friction = false;
  f.normal_damping = false;
  const Counts c = expect_engine_matches_all_pairs(sp);
  EXPECT_GT(c.caps, 10);
}

// A wall without tangential forces (normal only, as the caps), the pairs at the defaults.
TEST(ReferenceKernel, AWallWithoutFrictionPushesOnlyAlongTheNormal) {
  Scene sp = pack_scene(false);
  sp.force.wall_friction = false;
  const Counts c = expect_engine_matches_all_pairs(sp);
  EXPECT_GT(c.caps, 10);
}
