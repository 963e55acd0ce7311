// Whole-engine physics: closed forms, conservation laws, contact history across rebuilds,
// determinism and restart (the independent all-pairs reference: test_reference_kernel.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "grancyl/fill.hpp"
#include "grancyl/observables.hpp"
#include "grancyl/scene_warnings.hpp"
#include "grancyl/simulation.hpp"
#include "sim_helpers.hpp"

using namespace grancyl;
using grancyl::testing::grain;
using grancyl::testing::index_of;
using grancyl::testing::particle_scene;
using grancyl::testing::same_state;

using grancyl::testing::head_on;

TEST(HeadOnCollision, RestitutionAndDurationMatchSpringDashpot) {
  // Linear spring-dashpot, m_eff = m/2 = 0.5: e = exp(-beta pi / omega), t_c = pi / omega.
  const auto exact = spring_dashpot(1000, 5, 0.5);
  EXPECT_NEAR(exact.restitution, 0.702, 1e-3);
  for (double dt : {0.005, 0.0025, 0.001}) {
    const auto got = head_on(dt);
    // Contact duration is counted in whole steps: start and end each quantised to one step.
    EXPECT_NEAR(got.duration, exact.duration, 2.0 * dt) << "dt = " << dt;
    // Leapfrog with velocity-dependent damping: the damping impulse is sampled at half steps
    // and the contact starts/ends between steps, so e carries an O(dt / t_c) error; 1.5 dt/t_c
    // bounds it (0.106 at dt = 0.005, 0.021 at dt = 0.001).
    EXPECT_NEAR(got.restitution, exact.restitution, 1.5 * dt / exact.duration) << "dt = " << dt;
  }
  // Convergence: the error at dt = 0.001 is well below that at 0.005.
  const double e1 = std::abs(head_on(0.005).restitution - exact.restitution);
  const double e2 = std::abs(head_on(0.0005).restitution - exact.restitution);
  EXPECT_LT(e2, 0.5 * e1 + 1e-3);
}

TEST(HeadOnCollision, DifferentMassesUseReducedMass) {
  // A big grain (d = 1.8, m = 5.832) against a small one: m_eff = m1 m2 / (m1 + m2).
  auto a = grain(-1.0, 0, 15, 1.0), b = grain(0.5, 0, 15, 1.8, kBig);
  a.v = {1, 0, 0};
  b.v = {-1, 0, 0};
  Scene s = particle_scene({a, b});
  s.dt = 0.0005;
  Simulation sim(s);
  sim.run(4000);
  const auto& p = sim.particles();
  const std::size_t ia = index_of(p, 0), ib = index_of(p, 1);
  const double m1 = 1.0, m2 = std::pow(1.8, 3);
  const auto exact = spring_dashpot(1000, 5, m1 * m2 / (m1 + m2));
  // Within the bound the equal-mass test uses (1.5 dt / t_c = 0.008): m_eff = m_small instead
  // of the reduced mass would give 0.780 against 0.763.
  EXPECT_NEAR((p.vx[ib] - p.vx[ia]) / 2.0, exact.restitution, 1.5 * s.dt / exact.duration);
  // Momentum is conserved exactly by the pair force (Newton's third law).
  EXPECT_NEAR(m1 * p.vx[ia] + m2 * p.vx[ib], m1 * 1 - m2 * 1, 1e-10);
}

using grancyl::testing::energy_error;

TEST(ElasticLimit, EnergyConservedWithErrorScalingAsDtSquared) {
  const double err1 = energy_error(0.004, 3.0);
  const double err2 = energy_error(0.002, 3.0);
  EXPECT_LT(err1, 5e-3);
  // Velocity Verlet is second order: halving dt divides the energy error by about 4. The
  // contact onset (a kink in the force) falls at a different phase of the step for each dt,
  // so allow 2.5 to 6.5.
  const double ratio = err1 / err2;
  EXPECT_GT(ratio, 2.5) << err1 << " " << err2;
  EXPECT_LT(ratio, 6.5) << err1 << " " << err2;
}

TEST(RotatingWall, RollingGrainReachesNoSlip) {
  // One grain on the bottom of a turning drum: friction spins it up until its surface moves
  // with the wall at the contact point (v_s = 0, Eq. 4 with the wall moving at Omega x r).
  // Rolling without slip dissipates nothing in this model, so the grain then rocks about the
  // bottom like a pendulum, always rolling: check the slip, not the position. The rocking
  // needs a tangential force; f_g (static-friction-like) supplies it with almost no slip.
  // Both senses of rotation (Omega < 0 turns the wall the other way).
  for (const double W : {0.2, -0.2}) {
    SCOPED_TRACE("Omega = " + std::to_string(W));
    Scene s = particle_scene({grain(0, -14.0, 15, 1.0)});
    s.gravity = 5;
    s.drum.omega = W;
    Simulation sim(s);
    const double R = 15.0;
    double worst_late = 0, spin = 0;
    for (int k = 0; k < 20000; ++k) {
      sim.step();
      if (k < 15000) continue;
      const auto& p = sim.particles();
      const double rho = std::hypot(p.x[0], p.y[0]);
      const double gap = R - rho, nx = p.x[0] / rho, ny = p.y[0] / rho;
      // Contact point at gap/2 from the centre, radius R - gap/2 from the axis.
      const double rc = R - 0.5 * gap;
      const double wall_vx = -W * rc * ny, wall_vy = W * rc * nx;
      const double surf_vx = p.vx[0] - p.wz[0] * (0.5 * gap) * ny;  // v + w x (a rho_hat)
      const double surf_vy = p.vy[0] + p.wz[0] * (0.5 * gap) * nx;
      const double slip_t = (surf_vx - wall_vx) * (-ny) + (surf_vy - wall_vy) * nx;
      worst_late = std::max(worst_late, std::abs(slip_t));
      spin = p.wz[0];
    }
    EXPECT_LT(worst_late, 1e-3 * std::abs(W) * R);
    // Rolling on the wall's inside at the bottom: the grain spins the way the wall turns,
    // about (R - 1/2) / (1/2) = 29 times as fast (less while it rocks).
    EXPECT_GT(spin * W, 10 * W * W);
  }
}

// Gravity of any strength along -y: a lone grain falls as y0 + v0 t - g t^2 / 2, which the
// leapfrog (kick-drift-kick under a constant force) follows exactly, to rounding; x and z move
// at their constant speeds. g = 2.5, not the default 5, and a throw with a sideways speed.
TEST(Gravity, ALoneGrainFallsOnTheParabolaForAnyG) {
  for (double g : {2.5, 5.0, 9.81}) {
    auto a = grain(0.3, 5.0, 15.0);
    a.v = {0.2, 1.0, -0.1};
    Scene s = particle_scene({a});
    s.gravity = g;
    Simulation sim(s);
    const int steps = 200;  // t = 1: at most 5 lower, far from the wall (R = 15)
    sim.run(steps);
    const double t = steps * s.dt;
    const auto& p = sim.particles();
    EXPECT_NEAR(p.y[0], 5.0 + 1.0 * t - 0.5 * g * t * t, 1e-12) << g;
    EXPECT_NEAR(p.vy[0], 1.0 - g * t, 1e-12) << g;
    EXPECT_NEAR(p.x[0], 0.3 + 0.2 * t, 1e-12) << g;
    EXPECT_NEAR(p.z[0], 15.0 - 0.1 * t, 1e-12) << g;
  }
}

// An off-centre collision of two spinning grains of different size and species, with sliding
// friction and the slip spring, away from every wall and without gravity: the pair forces are
// equal and opposite and the torques -d_i w, -d_j w with w = r_ij x f_t / (d_i + d_j), so the
// total angular momentum sum m r x v + I w is conserved to rounding, with the solid sphere's
// I = m d^2 / 10 (m = d^3) computed here. An engine with another moment of inertia turns the
// same torques into other spins and breaks the balance: computed with I = m d^2 / 2.5 the sum
// is not conserved, which shows the check can fail.
TEST(Collision, FrictionalCollisionConservesAngularMomentumWithTheSolidSphereInertia) {
  auto a = grain(-0.62, 0.35, 15, 1.0, kSmall), b = grain(0.62, -0.3, 15.1, 1.4, kBig);
  a.v = {1.0, 0.0, 0.2};
  a.w = {0.5, -1.0, 3.0};
  b.v = {-0.8, 0.1, 0.0};
  b.w = {1.0, 0.0, -2.0};
  Scene s = particle_scene({a, b});
  Simulation sim(s);
  auto total = [&sim](double inertia_factor) {
    const auto& p = sim.particles();
    std::array<double, 3> L{0, 0, 0};
    for (std::size_t k = 0; k < p.size(); ++k) {
      const double d = p.diameter[k], m = d * d * d, I = inertia_factor * m * d * d;
      L[0] += m * (p.y[k] * p.vz[k] - p.z[k] * p.vy[k]) + I * p.wx[k];
      L[1] += m * (p.z[k] * p.vx[k] - p.x[k] * p.vz[k]) + I * p.wy[k];
      L[2] += m * (p.x[k] * p.vy[k] - p.y[k] * p.vx[k]) + I * p.wz[k];
    }
    return L;
  };
  const auto L0 = total(0.1), L0_wrong = total(0.4);
  const double wz0 = sim.particles().wz[index_of(sim.particles(), 0)];
  sim.run(600);  // t = 3: they meet at t = 0.1 and part again
  const auto L1 = total(0.1), L1_wrong = total(0.4);
  const auto& p = sim.particles();
  const std::size_t ia = index_of(p, 0), ib = index_of(p, 1);
  const double gap = std::sqrt(std::pow(p.x[ia] - p.x[ib], 2) + std::pow(p.y[ia] - p.y[ib], 2) +
                               std::pow(p.z[ia] - p.z[ib], 2));
  ASSERT_GT(gap, 1.2 + 0.1) << "the grains should have parted";
  ASSERT_GT(std::abs(p.wz[ia] - wz0), 0.1) << "friction should have changed the spins";
  const double scale = std::hypot(L0[0], L0[1], L0[2]);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(L1[c], L0[c], 1e-11 * scale) << c;
  double wrong = 0;
  for (int c = 0; c < 3; ++c) wrong = std::max(wrong, std::abs(L1_wrong[c] - L0_wrong[c]));
  EXPECT_GT(wrong, 1e-3 * scale);
}

TEST(RotatingWall, NonRollingGrainIsCarriedAtWallSpeed) {
  // Gravity off, grain pressed outward by its own circular motion at the wall speed: rigid
  // co-rotation (no slip at the contact) must be a steady state of the wall contact, so the
  // grain is carried round. This fails if the wall's tangential forces use the wrong wall
  // velocity (radius, sign, Omega); it starts without slip, so it cannot see friction missing
  // altogether: RollingGrainReachesNoSlip and BedIsCarriedUpTheRisingSide start with slip.
  for (const double W : {0.5, -0.5}) {
    SCOPED_TRACE("Omega = " + std::to_string(W));
    auto a = grain(0, -14.0, 15, 1.0);
    const double R = 15.0;
    a.v = {W * 14.0, 0, 0};  // rigid co-rotation velocity Omega z x r at its centre
    a.w = {0, 0, W};
    Scene s = particle_scene({a});
    s.drum.omega = W;
    s.gravity = 0;
    Simulation sim(s);
    sim.run(20000);  // radial ringing from the initial zero overlap is damped by gamma_n
    const auto& p = sim.particles();
    const double rho = std::hypot(p.x[0], p.y[0]);
    const double speed = std::hypot(p.vx[0], p.vy[0]);
    // Centripetal force m Omega^2 rho comes from the wall spring. The initial radial ringing
    // excites the one undamped mode left, rolling along the wall without slip, so the grain
    // may creep relative to the wall by a little; it is carried round at the wall's speed.
    EXPECT_NEAR(speed, std::abs(W) * rho, 5e-3 * std::abs(W) * rho);
    EXPECT_NEAR(p.wz[0], W, 2e-2 * std::abs(W));
    EXPECT_GT(rho, R - 1.0);
    const double angle = std::atan2(p.y[0], p.x[0]) - std::atan2(-14.0, 0.0);
    const double turned = std::remainder(angle - W * sim.time(), 2 * std::numbers::pi);
    EXPECT_NEAR(turned, 0.0, 0.02 * std::abs(W) * sim.time());
  }
}

TEST(RotatingWall, BedIsCarriedUpTheRisingSide) {
  // Omega about +z moves the wall bottom towards +x: the bed must climb the +x side and its
  // free surface tilt up towards +x (a positive dynamic angle of repose); Omega < 0 the other
  // way, the mirror image.
  for (const double W : {0.2, -0.2}) {
    SCOPED_TRACE("Omega = " + std::to_string(W));
    Scene s = default_scene();
    s.drum.diameter = 14;
    s.drum.length = 8;
    s.drum.omega = W;
    s.fill.n = 280;  // rho about 0.3
    s.threads = 2;
    Simulation sim(s);
    sim.run(6000);  // settle and spin up: about one revolution
    const auto& p = sim.particles();
    double cx = 0;
    for (std::size_t i = 0; i < p.size(); ++i) cx += p.x[i];
    cx /= static_cast<double>(p.size());
    ConfigView c{p.x, p.y, p.z, p.diameter, p.species, 14, 8, 1.8};
    const auto fit = fit_free_surface(c);
    const double sense = W > 0 ? 1.0 : -1.0;
    EXPECT_GT(sense * cx, 0.5);
    ASSERT_TRUE(fit.valid);
    EXPECT_GT(sense * fit.slope, 0.2);  // tan of the dynamic angle of repose
  }
}

// Omega < 0 is the mirror image of Omega > 0 in the plane x = 0: a bed started from the
// mirrored state (x -> -x, v_x -> -v_x, and the spin, an axial vector, (w_x, -w_y, -w_z)) in
// a drum turning the other way stays the mirror image of the original, grain by grain. The
// two runs sum the same forces in other orders (the cell lists are not mirror images), so they
// part by rounding that the bed's collisions amplify (measured: 8e-13 after 200 steps, 2e-11
// after these 400, 5e-9 after 1,000, 4e-4 after 2,000), so 1e-8 at 400 steps leaves a margin
// of 500, and a wall of the wrong sense in either run (its speed here 1.8) would part them
// by far more within a few steps.
TEST(Symmetry, AReversedDrumIsTheMirrorImage) {
  Scene s = default_scene();
  s.drum.diameter = 12;
  s.drum.length = 8;
  s.fill.n = 300;
  s.fill.initial_speed = 0.3;
  Simulation start(s);
  std::vector<ParticleSpec> ps, mirrored;
  const auto& p0 = start.particles();
  std::uint64_t h = 7;
  auto rnd = [&h] {
    h = h * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(h >> 11) * 0x1.0p-53 - 0.5;
  };
  for (std::size_t k = 0; k < p0.size(); ++k) {
    ParticleSpec q;
    q.r = {p0.x[k], p0.y[k] - 0.1, p0.z[k]};
    q.v = {p0.vx[k], p0.vy[k], p0.vz[k]};
    q.w = {rnd(), rnd(), rnd()};
    q.diameter = p0.diameter[k];
    q.species = static_cast<Species>(p0.species[k]);
    ps.push_back(q);
    q.r[0] = -q.r[0];
    q.v[0] = -q.v[0];
    q.w = {q.w[0], -q.w[1], -q.w[2]};
    mirrored.push_back(q);
  }
  Scene a = particle_scene(ps, 12, 8), b = particle_scene(mirrored, 12, 8);
  a.gravity = b.gravity = 5;
  a.drum.omega = 0.3;
  b.drum.omega = -0.3;
  Simulation sa(a), sb(b);
  sa.run(400);
  sb.run(400);
  const auto &pa = sa.particles(), &pb = sb.particles();
  double worst = 0, moved = 0;
  for (std::size_t k = 0; k < pa.size(); ++k) {
    const std::size_t j = index_of(pb, pa.id[k]);
    const double got[9] = {-pb.x[j], pb.y[j],  pb.z[j],   -pb.vx[j], pb.vy[j],
                           pb.vz[j], pb.wx[j], -pb.wy[j], -pb.wz[j]};
    const double want[9] = {pa.x[k],  pa.y[k],  pa.z[k],  pa.vx[k], pa.vy[k],
                            pa.vz[k], pa.wx[k], pa.wy[k], pa.wz[k]};
    for (int c = 0; c < 9; ++c) worst = std::max(worst, std::abs(got[c] - want[c]));
    moved = std::max(moved, std::hypot(pa.x[k] - ps[pa.id[k]].r[0], pa.y[k] - ps[pa.id[k]].r[1]));
  }
  EXPECT_GT(moved, 0.05);  // the bed did move
  EXPECT_LT(worst, 1e-8);
}

TEST(ObliqueImpact, TransverseForceCappedAndTorqueFromContactPoint) {
  // A spinning grain grazes the resting wall: the slip is fast, so f_s sits at its Coulomb cap
  // mu |f_n| (f_g off so that f_t is exactly transverse), and the torque is -(1/2) r_ij x f_t.
  auto a = grain(0, -13.9, 15, 1.0);
  a.v = {3.0, -1.0, 0};
  a.w = {0, 0, 20};
  Scene s = particle_scene({a});
  s.force.tangential_spring = false;
  Simulation sim(s);
  int capped = 0, touching = 0;
  for (int k = 0; k < 400; ++k) {
    sim.step();
    const auto& p = sim.particles();
    const double rho = std::hypot(p.x[0], p.y[0]);
    const double gap = 15.0 - rho;
    if (gap >= 1.0) continue;
    ++touching;
    const double nx = -p.x[0] / rho, ny = -p.y[0] / rho;  // wall normal, into the drum
    const double fn = p.fx[0] * nx + p.fy[0] * ny;
    const double ftx = p.fx[0] - fn * nx, fty = p.fy[0] - fn * ny, ftz = p.fz[0];
    const double ft = std::sqrt(ftx * ftx + fty * fty + ftz * ftz);
    const double mu = s.force.mu_wall[kSmall];
    EXPECT_LE(ft, mu * std::abs(fn) * (1 + 1e-12) + 1e-12);
    if (std::abs(ft - mu * std::abs(fn)) < 1e-9 * std::abs(fn)) ++capped;
    // r_ij = -gap * rho_hat = gap * n: torque z = -(1/2) gap (n x f_t)_z.
    EXPECT_NEAR(p.tz[0], -0.5 * gap * (nx * fty - ny * ftx), 1e-9 * (1 + std::abs(p.tz[0])));
  }
  EXPECT_GT(touching, 5);
  EXPECT_GT(capped, 3);
}

TEST(ContactHistory, SurvivesNeighbourRebuildsAndIsDroppedOnSeparation) {
  // Two grains in sliding contact (pressed together by opposite y velocities is not needed:
  // they start overlapping and slide past each other slowly).
  auto make = [](double skin) {
    auto a = grain(0, 0, 15, 1.0), b = grain(0.97, 0, 15, 1.0);
    a.v = {0, 0.05, 0};
    b.v = {0, -0.05, 0};
    Scene s = particle_scene({a, b});
    s.neighbour.skin = skin;
    s.force.gamma_n = 0;  // keep them together longer
    return s;
  };
  Simulation frequent(make(0.06)), rare(make(1.5));
  double max_u = 0;
  for (int k = 0; k < 200; ++k) {
    frequent.step();
    rare.step();
    const auto h1 = frequent.contact_history(), h2 = rare.contact_history();
    ASSERT_EQ(h1.size(), h2.size());
    for (std::size_t c = 0; c < h1.size(); ++c) {
      const double sgn = h1[c].id_i == h2[c].id_i ? 1.0 : -1.0;
      EXPECT_DOUBLE_EQ(h1[c].uy, sgn * h2[c].uy);
      max_u = std::max(max_u, std::abs(h1[c].uy));
    }
  }
  EXPECT_GT(frequent.neighbour_stats().rebuilds, rare.neighbour_stats().rebuilds + 5);
  EXPECT_GT(max_u, 1e-3);  // the history was really exercised
  // Push them apart: once separated there is no history left.
  Simulation sep(make(0.3));
  sep.run(4000);
  EXPECT_TRUE(sep.contact_history().empty());
}

namespace {

Scene small_drum(int threads) {
  Scene s = default_scene();
  s.drum.diameter = 14;
  s.drum.length = 12;
  s.fill.n = 900;
  s.threads = threads;
  return s;
}

}  // namespace

TEST(Determinism, SameSeedSameBitsAndIndependentOfThreadCount) {
  Simulation a(small_drum(1)), b(small_drum(1)), c(small_drum(2));
  a.run(1500);
  b.run(1500);
  c.run(1500);
  EXPECT_TRUE(same_state(a, b));
  // Each particle sums its pair forces in list order, whatever the thread schedule.
  EXPECT_TRUE(same_state(a, c));
  Scene other = small_drum(1);
  other.fill.seed = 2;
  Simulation d(other);
  d.run(10);
  EXPECT_FALSE(same_state(a, d));
}

TEST(Determinism, EveryInstructionSetGivesTheSameBits) {
  // The pair kernel is compiled for AVX-512 (reading packed records), AVX2 and the baseline,
  // and the list build's candidate test for AVX-512 and the baseline; no FMA contraction and
  // the same operation order per pair make them agree to the last bit (GRANCYL_ISA picks
  // one). Every specialisation of the kernel: the default scene (history, species table,
  // caps), periodic, k_g = 0 with one gamma_s, no tangential forces at all.
  std::vector<std::pair<std::string, Scene>> scenes;
  scenes.emplace_back("default", small_drum(1));
  Scene periodic = small_drum(1);
  periodic.drum.periodic = true;
  scenes.emplace_back("periodic", periodic);
  Scene plain = small_drum(1);
  plain.force.k_g = 0.0;
  plain.force.gamma_s = {{{4.0, 4.0}, {4.0, 4.0}}};
  plain.force.mu = {{{0.3, 0.3}, {0.3, 0.3}}};
  scenes.emplace_back("k_g = 0, one gamma_s", plain);
  Scene frictionless = small_drum(1);
  frictionless.force.sliding_friction = false;
  frictionless.force.tangential_spring = false;
  scenes.emplace_back("no tangential forces", frictionless);
  // GRANCYL_ISA falls back to what the CPU has: without AVX-512 the third run is AVX2 again.
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx512f"))
    std::printf("[ note ] this CPU lacks AVX-512: the avx512 runs fall back to %s\n",
                __builtin_cpu_supports("avx2") ? "avx2" : "generic");
  for (const auto& [name, scene] : scenes) {
    std::vector<std::unique_ptr<Simulation>> sims;
    for (const char* isa : {"generic", "avx2", "avx512"}) {
      ::setenv("GRANCYL_ISA", isa, 1);
      sims.push_back(std::make_unique<Simulation>(scene));
      sims.back()->run(600);
    }
    ::unsetenv("GRANCYL_ISA");
    EXPECT_TRUE(same_state(*sims[0], *sims[1])) << name << ": avx2";
    EXPECT_TRUE(same_state(*sims[0], *sims[2])) << name << ": avx512";
    Simulation other_seed = [&] {
      Scene s = scene;
      s.fill.seed = 7;
      return Simulation(s);
    }();
    other_seed.run(600);
    EXPECT_FALSE(same_state(*sims[0], other_seed)) << name;  // the comparison can fail
  }
}

TEST(Determinism, PackingTheKernelRecordsWhileKickingGivesTheSameBits) {
  // Large drums pack the AVX-512 kernel's records during the first half kick, small ones in a
  // pass of their own (simulation_setup.cpp); GRANCYL_PACK_WHILE_KICKING forces either.
  std::vector<std::unique_ptr<Simulation>> sims;
  for (const char* pack : {"0", "1"})
    for (int threads : {1, 2}) {
      ::setenv("GRANCYL_PACK_WHILE_KICKING", pack, 1);
      sims.push_back(std::make_unique<Simulation>(small_drum(threads)));
      sims.back()->run(800);
    }
  ::unsetenv("GRANCYL_PACK_WHILE_KICKING");
  for (std::size_t k = 1; k < sims.size(); ++k) EXPECT_TRUE(same_state(*sims[0], *sims[k])) << k;
}

TEST(Determinism, RestartFromSavedStateIsBitwiseIdentical) {
  // The capped drum, and a periodic one with the wall's spring alone (k_g = 0, k_g_wall 500:
  // the wall slips are the only history), saved at a step between two list rebuilds.
  Scene periodic = small_drum(2);
  periodic.drum.periodic = true;
  periodic.force.k_g = 0;
  for (const Scene& s : {small_drum(2), periodic}) {
    SCOPED_TRACE(s.drum.periodic ? "periodic, wall spring only" : "capped");
    Simulation straight(s);
    straight.run(2000);
    Simulation first(s);
    first.run(1003);
    SimulationState saved = first.save_state();
    if (s.force.k_g > 0) {
      ASSERT_FALSE(saved.contacts.empty());
    }
    Simulation resumed(s, std::move(saved));
    resumed.run(997);
    EXPECT_EQ(resumed.step_count(), straight.step_count());
    EXPECT_TRUE(same_state(straight, resumed));
    EXPECT_EQ(resumed.contact_history().size(), straight.contact_history().size());
  }
}

TEST(Stability, BlowUpIsDetectedAndNamesStepParticleAndOverlap) {
  Scene s = small_drum(1);
  s.force.k_n = 1e5;
  s.dt = 0.02;  // far past the collision-time limit
  s.fill.initial_speed = 2.0;
  Simulation sim(s);
  try {
    sim.run(20000);
    FAIL() << "no blow-up detected";
  } catch (const SimulationError& e) {
    EXPECT_GT(e.step(), 0);
    const std::string what = e.what();
    EXPECT_NE(what.find("blow-up at step " + std::to_string(e.step())), std::string::npos) << what;
    EXPECT_NE(what.find("particle " + std::to_string(e.particle_id()) + " overlaps"),
              std::string::npos)
        << what;
    // The overlap, as a length and as a fraction of the contact diameter d_c: past the 50 %
    // bound, and the two consistent (d_c between the smallest grain at the growth stage's
    // smallest scale, 0.35 x 0.92, and b d_s = 2.02).
    const auto by = what.find(" by "), pct = what.find("% of the contact diameter");
    ASSERT_NE(by, std::string::npos) << what;
    ASSERT_NE(pct, std::string::npos) << what;
    EXPECT_NEAR(std::stod(what.substr(by + 4)), e.overlap(), 1e-5 * e.overlap()) << what;
    const double fraction = std::stod(what.substr(what.find('(', by) + 1)) / 100;
    EXPECT_GT(fraction, kBlowUpOverlap) << what;
    const double d_c = e.overlap() / fraction;
    EXPECT_GT(d_c, 0.35 * (kSmallDiameter - kDiameterSpread) - 1e-9) << what;
    EXPECT_LT(d_c, 1.8 * kSmallDiameter + 1e-9) << what;
    // ... and its likely cause: dt is 0.02 against t_c = 0.0063 at k_n = 10^5.
    EXPECT_NE(std::string(e.what()).find("dt: dt = 0.02 is more than t_c / 10"), std::string::npos)
        << e.what();
  }
}

TEST(Stability, BedSettlesWithBoundedEnergyAndNoEscape) {
  Simulation sim(small_drum(2));
  sim.run(6000);
  const auto& p = sim.particles();
  double ke_max = 0;
  for (int k = 0; k < 10; ++k) {
    sim.run(500);
    ke_max = std::max(ke_max, sim.kinetic_energy() / p.size());
  }
  // Rigid rotation of the bed at Omega = 0.2 in a drum of radius 7 has KE/N below 1.
  EXPECT_LT(ke_max, 2.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_LT(std::hypot(p.x[i], p.y[i]), 7.0);
    ASSERT_GT(p.z[i], 0.0);
    ASSERT_LT(p.z[i], 12.0);
  }
}

TEST(Fill, RhoMapsToNThroughTheEffectiveVolume) {
  // docs/model.md: N = round(rho V_eff / v_nom), V_eff = pi (D - 1)^2 (L - 1) / 4 (L for L - 1
  // in a periodic drum), v_nom = (pi / 6) d_s^3 ((1 - f) + f b^3), f = 1 / (1 + b^3) for equal
  // volumes. Run E (rho 0.30, D 30, L 120, b 1.8): 18,653, 0.8 % below Table I's 18,800.
  Scene s = default_scene();
  s.fill.n.reset();
  s.fill.rho = 0.30;
  const double pi = std::numbers::pi, b3 = 1.8 * 1.8 * 1.8, f = 1 / (1 + b3);
  const double v_nom = pi / 6 * std::pow(kSmallDiameter, 3) * ((1 - f) + f * b3);
  EXPECT_EQ(resolved_particle_count(s), std::llround(0.30 * pi * 29 * 29 * 119 / 4 / v_nom));
  EXPECT_EQ(resolved_particle_count(s), 18653);
  EXPECT_NEAR(fill_density(s, 18653), 0.30, 0.30 / 18653);  // the inverse, to one grain
  s.drum.periodic = true;                                   // no end caps: the whole length
  EXPECT_EQ(resolved_particle_count(s), std::llround(0.30 * pi * 29 * 29 * 120 / 4 / v_nom));
  s.drum.periodic = false;
  s.fill.big_fraction = 0.25;  // a number fraction of its own
  const double v_q = pi / 6 * std::pow(kSmallDiameter, 3) * (0.75 + 0.25 * b3);
  EXPECT_EQ(resolved_particle_count(s), std::llround(0.30 * pi * 29 * 29 * 119 / 4 / v_q));
}

TEST(InitialState, LatticeHasNoOverlapsAndRequestedComposition) {
  for (auto init : {InitialState::kMixed, InitialState::kPresegregated}) {
    Scene s = small_drum(1);
    s.fill.initial = init;
    Simulation sim(s);
    const auto& p = sim.particles();
    ASSERT_EQ(p.size(), 900u);
    int nbig = 0;
    for (auto c : p.species) nbig += c;
    EXPECT_EQ(nbig, static_cast<int>(std::lround(900 * big_number_fraction(s.fill))));
    EXPECT_LT(sim.neighbour_stats().contacts_per_particle, 1e-9);  // nothing touches at t = 0
    if (init == InitialState::kPresegregated) {
      for (std::size_t i = 0; i < p.size(); ++i)
        EXPECT_EQ(p.species[i] == kBig, p.z[i] >= 6.0) << p.z[i];
    }
  }
}

// fill.initial_speed: every grain of a lattice fill starts at exactly that speed, in a random
// direction (their mean velocity is as small as N random directions give: |<v>| ~ s / sqrt(N)).
TEST(InitialState, EveryGrainStartsAtTheInitialSpeedInARandomDirection) {
  Scene s = default_scene();
  s.drum.diameter = 12;
  s.drum.length = 10;
  s.fill.n = 500;
  s.fill.initial_speed = 0.37;
  Simulation sim(s);
  const auto& p = sim.particles();
  double mx = 0, my = 0, mz = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_NEAR(std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]), 0.37, 1e-14)
        << "grain " << p.id[i];
    mx += p.vx[i], my += p.vy[i], mz += p.vz[i];
  }
  const double n = static_cast<double>(p.size());
  // Each component of the mean has standard deviation s / sqrt(3 N) = 0.0096: 5 sigma.
  const double bound = 5 * 0.37 / std::sqrt(3 * n);
  EXPECT_LT(std::abs(mx / n), bound);
  EXPECT_LT(std::abs(my / n), bound);
  EXPECT_LT(std::abs(mz / n), bound);
}

TEST(InitialState, PresegregatedBlocksStartALevelBed) {
  // Each block as long as its share of its species' volume: grain volume per unit length the
  // same in every block. With equal lengths an odd count (3: two small blocks, one big) put
  // all the big volume into one block, a bed about twice as deep there (per-length volumes
  // 1 : 2 : 1). The lattice's planes quantise each block's content by about a plane spacing
  // (~1) in 8-34 length units, and the end caps take half a grain at each end: 25 % allowed.
  for (const int blocks : {2, 3, 5}) {
    for (const std::optional<double> fraction : {std::optional<double>{}, std::optional(0.3)}) {
      if (blocks == 5 && fraction) continue;  // small blocks of 4.6: quantised beyond 25 %
      Scene s = small_drum(1);
      s.drum.length = 48;
      s.fill.n = 3600;
      s.fill.initial = InitialState::kPresegregated;
      s.fill.blocks = blocks;
      s.fill.big_fraction = fraction;
      const Simulation sim(s);
      const auto& p = sim.particles();
      // The block edges from the species' volumes as placed, independently of the code's.
      double v_big = 0, v_small = 0;
      for (std::size_t i = 0; i < p.size(); ++i)
        (p.species[i] == kBig ? v_big : v_small) += std::pow(p.diameter[i], 3);
      const int n_small = (blocks + 1) / 2, n_big = blocks / 2;
      const double phi = v_big / (v_big + v_small);
      std::vector<double> edges{0};
      for (int k = 0; k < blocks; ++k)
        edges.push_back(edges.back() + s.drum.length * (k % 2 ? phi / n_big : (1 - phi) / n_small));
      std::vector<double> per_length;
      for (int k = 0; k < blocks; ++k) {
        double v = 0;
        for (std::size_t i = 0; i < p.size(); ++i)
          if (p.z[i] >= edges[k] && p.z[i] < edges[k + 1]) v += std::pow(p.diameter[i], 3);
        per_length.push_back(v / (edges[k + 1] - edges[k]));
      }
      const auto [lo, hi] = std::minmax_element(per_length.begin(), per_length.end());
      EXPECT_LT(*hi / *lo, 1.25) << blocks << " blocks, big fraction "
                                 << (fraction ? std::to_string(*fraction) : "equal volumes")
                                 << ": per-length volumes " << ::testing::PrintToString(per_length);
    }
  }
}

TEST(InitialState, PresegregatedBlocksAreNeverThinnerThanABigGrain) {
  // Few big grains: their share of L (a volume fraction 0.056, 0.28 per block in 4 blocks of
  // L = 20) is thinner than one grain; each big block is then b d_s long and every one holds
  // big grains, the small blocks the rest of L.
  Scene s = small_drum(1);
  s.drum.length = 20;
  s.fill.n = 1500;
  s.fill.initial = InitialState::kPresegregated;
  s.fill.blocks = 9;
  s.fill.big_fraction = 0.01;
  const double d_max = s.fill.b * kSmallDiameter;
  const auto len = presegregated_block_lengths(s.fill, s.drum.length, s.fill.blocks);
  EXPECT_DOUBLE_EQ(len.big, d_max);
  EXPECT_DOUBLE_EQ(len.small, (20 - 4 * d_max) / 5);
  const Simulation sim(s);
  const auto& p = sim.particles();
  std::vector<int> bigs_in_block(4, 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.species[i] != kBig) continue;
    const double pair = len.small + len.big;
    const int k = static_cast<int>(p.z[i] / pair);
    ASSERT_LT(k, 4) << p.z[i];
    EXPECT_GE(p.z[i] - k * pair, len.small) << p.z[i];
    ++bigs_in_block[static_cast<std::size_t>(k)];
  }
  for (int k = 0; k < 4; ++k) EXPECT_GT(bigs_in_block[static_cast<std::size_t>(k)], 0) << k;
}

TEST(InitialState, PeriodicLatticeStartHasNoOverlapAcrossTheSeam) {
  // Brute force over all pairs with the minimum image along z, independent of the neighbour
  // list: the lowest layer's grains (z = 0) have images at z = L beside the top layer. Lengths
  // stepped by 0.1 through more than the big sublattice's period (2 h = 2.29 at full size) put
  // its top layer at every distance from the seam; before the fix L = 12.1-12.3 and 14.3-14.4
  // overlapped two big grains by up to 15 %.
  for (auto init : {InitialState::kMixed, InitialState::kPresegregated}) {
    for (int k = 0; k <= 24; ++k) {
      const double length = 12.0 + 0.1 * k;
      Scene s = small_drum(1);
      s.drum.periodic = true;
      s.drum.length = length;
      s.fill.initial = init;
      const Simulation sim(s);
      const SimulationState st = sim.save_state();
      const auto& p = st.particles;
      double worst = 1;  // smallest distance / contact distance of any pair
      for (std::size_t i = 0; i < p.size(); ++i)
        for (std::size_t j = i + 1; j < p.size(); ++j) {
          double dz = p.z[i] - p.z[j];
          dz -= length * std::round(dz / length);
          const double r =
              std::sqrt(std::pow(p.x[i] - p.x[j], 2) + std::pow(p.y[i] - p.y[j], 2) + dz * dz);
          worst = std::min(worst, r / (0.5 * st.grow * (p.diameter[i] + p.diameter[j])));
        }
      EXPECT_GE(worst, 1.0) << (init == InitialState::kMixed ? "mixed" : "presegregated")
                            << ", L = " << length;
    }
  }
}

TEST(InitialState, MixedStartIsMixedAtEveryHeightEvenForSmallSizeRatio) {
  // Equal volumes at b = 1.3 means 31 % bigs by number; the start must not layer them.
  for (double b : {1.8, 1.5, 1.3}) {
    Scene s = default_scene();
    s.drum.diameter = 16;
    s.drum.length = 12;
    s.fill.b = b;
    s.fill.n = 900;
    Simulation sim(s);
    const auto& p = sim.particles();
    std::vector<std::pair<double, int>> by_height;
    for (std::size_t i = 0; i < p.size(); ++i) by_height.push_back({p.y[i], p.species[i]});
    std::sort(by_height.begin(), by_height.end());
    const double f = big_number_fraction(s.fill);
    // Fraction of bigs in the lowest, middle and highest thirds of the grains.
    for (int third = 0; third < 3; ++third) {
      int big = 0, count = 0;
      for (std::size_t k = third * p.size() / 3; k < (third + 1) * p.size() / 3; ++k) {
        big += by_height[k].second;
        ++count;
      }
      // A random draw of species: binomial sigma = sqrt(f (1 - f) / 300), 0.020 at b = 1.8
      // (f 0.146) to 0.027 at b = 1.3 (f 0.31); 4 sigma. A layered start (bigs in the lower
      // or upper third) is off by more than f / 2.
      const double sigma = std::sqrt(f * (1 - f) / count);
      EXPECT_NEAR(static_cast<double>(big) / count, f, 4 * sigma)
          << "b = " << b << ", third " << third;
    }
    EXPECT_LT(sim.neighbour_stats().contacts_per_particle, 1e-9);
  }
}

TEST(InitialState, LooseLatticeStartsDenseAndItsCollapseDoesNotBlowUp) {
  // Table I run V (D = 40, rho = 0.18, presegregated): on a lattice spaced for big-small
  // neighbours its top grains stood 18.7 above the settled bed, fell freely and two big grains
  // met at a compression of 47 % of their diameter at step 543, a blow-up. Such a start is now
  // placed denser at reduced size and grows; E's start, whose collapse is safe, is unchanged.
  Scene v = default_scene();
  v.drum.diameter = 40;
  v.drum.length = 160;
  v.fill.n = 27900;
  v.fill.initial = InitialState::kPresegregated;
  v.threads = 2;
  Simulation sim(v);
  EXPECT_LT(sim.save_state().grow, 1.0);
  double top = -20;
  for (double y : sim.particles().y) top = std::max(top, y);
  // Settled surface about -8.4; an estimated compression of at most 0.4 allows a fall of 15.8.
  EXPECT_LT(top, 7.4);  // was 10.3
  EXPECT_NO_THROW(sim.run(600));

  Scene e = default_scene();  // run E
  e.fill.n = 18800;
  EXPECT_EQ(Simulation(e).save_state().grow, 1.0);
}

TEST(WallSpring, WallKgWorksWithoutPairSpring) {
  // k_g = 0 between grains but k_g_wall > 0: the wall still keeps its slip history.
  auto g = grain(0, -14.0, 15, 1.0);
  Scene s = particle_scene({g});
  s.gravity = 5;
  s.drum.omega = 0.2;
  s.force.k_g = 0;
  s.force.k_g_wall = 500;
  Simulation sim(s);
  sim.run(50);
  const auto& p = sim.particles();
  EXPECT_NE(p.uwx[0] * p.uwx[0] + p.uwy[0] * p.uwy[0] + p.uwz[0] * p.uwz[0], 0.0);
  Scene none = s;
  none.force.k_g_wall = 0;
  Simulation sim2(none);
  sim2.run(50);
  EXPECT_EQ(sim2.particles().uwx[0], 0.0);
}
