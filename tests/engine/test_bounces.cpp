// Normal impacts at stiffness and damping other than the paper's k_n = 1000, gamma_n = 5,
// against the linear spring-dashpot closed form (grancyl::spring_dashpot): grain on grain
// (m_eff = m/2), grain on an end cap and grain on the curved wall (m_eff = m, the drum being
// rigid). The bounce is normal to the contact, so the tangential terms stay at zero and e and
// t_c are those of Eqs. (1) and (2) alone. Last, elastic pairs that meet across the seam of a
// periodic drum.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "grancyl/fill.hpp"
#include "grancyl/simulation.hpp"
#include "sim_helpers.hpp"

using namespace grancyl;
using grancyl::testing::grain;
using grancyl::testing::index_of;
using grancyl::testing::particle_scene;

namespace {

constexpr double kDt = 0.0002;

struct Bounce {
  double restitution = 0, duration = 0;
};

// Runs `s` for one time unit; `in_contact` says from the state whether the contact is on, and
// `normal_speed` gives the approach speed along the contact normal (before: 1).
Bounce bounce(Scene s, const std::function<bool(const Particles&)>& in_contact,
              const std::function<double(const Particles&)>& normal_speed) {
  s.dt = kDt;
  Simulation sim(s);
  int contact_steps = 0;
  for (int k = 0; k < static_cast<int>(1.0 / kDt); ++k) {
    sim.step();
    contact_steps += in_contact(sim.particles()) ? 1 : 0;
  }
  return {-normal_speed(sim.particles()), contact_steps * kDt};
}

void set_contact_law(Scene& s, double k_n, double gamma_n) {
  s.force.k_n = k_n;
  s.force.gamma_n = gamma_n;
}

// Within whole steps for the duration (its start and end each fall between two steps) and,
// for e, 1.5 dt / t_c: the damping impulse is sampled at half steps (HeadOnCollision in
// test_simulation.cpp has the convergence in dt).
void expect_closed_form(const Bounce& got, const SpringDashpot& exact) {
  EXPECT_NEAR(got.duration, exact.duration, 2.0 * kDt);
  EXPECT_NEAR(got.restitution, exact.restitution, 1.5 * kDt / exact.duration);
}

struct Law {
  double k_n, gamma_n;
};
// Stiffer and more damped, soft and elastic, stiff with the paper's damping.
constexpr Law kLaws[] = {{1e4, 20}, {300, 0}, {2000, 5}};

std::string name(const Law& l) {
  return "k_n " + std::to_string(l.k_n) + " gamma_n " + std::to_string(l.gamma_n);
}

}  // namespace

TEST(Bounce, GrainOnGrainFollowsTheSpringDashpotAtOtherCoefficients) {
  for (const Law& law : kLaws) {
    SCOPED_TRACE(name(law));
    auto a = grain(-0.55, 0, 15), b = grain(0.55, 0, 15);
    a.v = {1, 0, 0};
    b.v = {-1, 0, 0};
    Scene s = particle_scene({a, b});
    set_contact_law(s, law.k_n, law.gamma_n);
    const Bounce got = bounce(
        s, [](const Particles& p) { return std::abs(p.x[0] - p.x[1]) < 1.0; },
        [](const Particles& p) {  // half the closing speed: each grain came in at 1
          const std::size_t ia = index_of(p, 0), ib = index_of(p, 1);
          return (p.vx[ia] - p.vx[ib]) / 2.0;
        });
    expect_closed_form(got, spring_dashpot(law.k_n, law.gamma_n, 0.5));
  }
}

TEST(Bounce, GrainOnAnEndCapFollowsTheSpringDashpotAtOtherCoefficients) {
  for (const Law& law : kLaws) {
    SCOPED_TRACE(name(law));
    // The cap acts while z < d: the grain starts 0.05 away, coming in at 1.
    auto a = grain(0, 0, 1.05);
    a.v = {0, 0, -1};
    Scene s = particle_scene({a});
    set_contact_law(s, law.k_n, law.gamma_n);
    const Bounce got = bounce(
        s, [](const Particles& p) { return p.z[0] < 1.0; },
        [](const Particles& p) { return -p.vz[0]; });
    expect_closed_form(got, spring_dashpot(law.k_n, law.gamma_n, 1.0));
  }
}

TEST(Bounce, GrainOnTheCurvedWallFollowsTheSpringDashpotAtOtherCoefficients) {
  for (const Law& law : kLaws) {
    SCOPED_TRACE(name(law));
    // The wall acts while R - rho < d (R = 15): radially in at 1 from 0.05 away, the drum at
    // rest, so the slip is zero and only f_n acts.
    auto a = grain(0, -13.95, 15);
    a.v = {0, -1, 0};
    Scene s = particle_scene({a});
    set_contact_law(s, law.k_n, law.gamma_n);
    const Bounce got = bounce(
        s, [](const Particles& p) { return 15.0 - std::hypot(p.x[0], p.y[0]) < 1.0; },
        [](const Particles& p) { return -p.vy[0]; });
    expect_closed_form(got, spring_dashpot(law.k_n, law.gamma_n, 1.0));
  }
}

// Head-on pairs that meet across the seam of an axially periodic drum (L = 20), and lone
// grains that cross it, elastic everywhere (no damping, no tangential terms): each pair
// swaps its velocities as equal masses do, the total energy, springs across the seam
// included, is conserved up to the integrator's error, and the axial momentum to rounding
// (nothing acts along z but the pairs).
TEST(Bounce, AcrossThePeriodicSeamPairsSwapVelocitiesAndConserveEnergy) {
  const double L = 20;
  std::vector<ParticleSpec> ps;
  for (int k = 0; k < 16; ++k) {
    const double x = -7.5 + 5.0 * (k % 4), y = -7.5 + 5.0 * (k / 4);
    const double offset = 0.00037 * k;  // impacts at different phases of the step grid
    auto a = grain(x, y, L - 0.6 - offset), b = grain(x, y, 0.6 + offset);
    a.v = {0, 0, 1};
    b.v = {0, 0, -1};
    ps.push_back(a);
    ps.push_back(b);
    auto c = grain(x + 2.0, y + 1.0, L - 1.0);  // crosses the seam alone at 2
    c.v = {0, 0, 2.0};
    ps.push_back(c);
  }
  Scene s = particle_scene(ps, 30, L);
  s.drum.periodic = true;
  s.dt = 0.001;
  s.force.normal_damping = false;
  s.force.sliding_friction = false;
  s.force.tangential_spring = false;
  s.force.wall_friction = false;
  Simulation sim(s);
  const double e0 = sim.kinetic_energy() + sim.potential_energy();
  auto axial_momentum = [&] {
    const auto& p = sim.particles();
    double pz = 0;
    for (std::size_t i = 0; i < p.size(); ++i) pz += std::pow(p.diameter[i], 3) * p.vz[i];
    return pz;
  };
  const double pz0 = axial_momentum();
  double worst = 0;
  for (int k = 0; k < 1500; ++k) {  // 1.5 time units: every pair meets and parts
    sim.step();
    worst = std::max(worst, std::abs(sim.kinetic_energy() + sim.potential_energy() - e0));
  }
  // Leapfrog carries an elastic contact's energy with an error of order (dt / t_c)^2, here
  // 2.0e-4 (t_c = pi / sqrt(2 k_n) = 0.070, dt / t_c = 0.014), during the contact and after
  // it: the speeds come out of it within a few times that of the speeds that went in.
  // Relative to the colliding pairs' energy (the lone grains' is carried exactly).
  double e_pairs = 0;
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (i % 3 != 2) e_pairs += 0.5 * std::pow(ps[i].diameter, 3) * ps[i].v[2] * ps[i].v[2];
  const double tol = 3 * std::pow(s.dt * std::sqrt(2 * s.force.k_n) / std::numbers::pi, 2);
  EXPECT_LT(worst / e_pairs, tol);
  EXPECT_NEAR(axial_momentum(), pz0, 1e-12 * static_cast<double>(ps.size()));
  const auto& p = sim.particles();
  for (std::uint32_t k = 0; k < 16; ++k) {
    const std::size_t ia = index_of(p, 3 * k), ib = index_of(p, 3 * k + 1);
    const std::size_t ic = index_of(p, 3 * k + 2);
    EXPECT_NEAR(p.vz[ia], -1.0, tol) << "pair " << k;
    EXPECT_NEAR(p.vz[ib], 1.0, tol) << "pair " << k;
    EXPECT_EQ(p.vz[ic], 2.0) << "lone grain " << k;
    EXPECT_GE(p.z[ic], 0.0);
    EXPECT_LT(p.z[ic], L);
  }
}

// While a dense start grows (grow < 1), the curved wall and the end caps act on a grain at its
// present diameter grow d: f_n = k_n (grow d - gap) along the normal (no damping, no
// tangential terms here, so that is the whole force). One grain at the wall and one at each
// cap, checked after one step from grow = 0.8 (the step grows them by dt / t_grow first).
TEST(GrowthStage, TheWallAndTheCapsActAtTheGrownDiameter) {
  const double R = 15, L = 30, d = 1.0;
  auto w = grain(0, -(R - 0.75), 15, d);  // 0.75 from the wall: touching at 0.8 d
  auto lo = grain(5, 0, 0.75, d), hi = grain(-5, 0, L - 0.75, d);
  Scene s = particle_scene({w, lo, hi}, 2 * R, L);
  s.force.normal_damping = false;
  s.force.wall_friction = false;
  SimulationState state = Simulation(s).save_state();
  state.grow = 0.8;
  Simulation sim(s, std::move(state));
  sim.run(1);
  const double grown = sim.save_state().grow;
  ASSERT_GT(grown, 0.8);
  ASSERT_LT(grown, 1.0);
  const auto& p = sim.particles();
  const double k_n = s.force.k_n, tol = 1e-12 * k_n;
  const std::size_t iw = index_of(p, 0), ilo = index_of(p, 1), ihi = index_of(p, 2);
  const double rho = std::hypot(p.x[iw], p.y[iw]);
  const double fw = k_n * (grown * d - (R - rho));  // inward, along -r_hat
  EXPECT_GT(fw, 0);
  EXPECT_NEAR(p.fx[iw], -fw * p.x[iw] / rho, tol);
  EXPECT_NEAR(p.fy[iw], -fw * p.y[iw] / rho, tol);
  EXPECT_NEAR(p.fz[iw], 0.0, tol);
  EXPECT_GT(grown * d - p.z[ilo], 0);
  EXPECT_NEAR(p.fz[ilo], k_n * (grown * d - p.z[ilo]), tol);
  EXPECT_NEAR(p.fz[ihi], -k_n * (grown * d - (L - p.z[ihi])), tol);
  EXPECT_NEAR(p.fx[ilo], 0.0, tol);
}
