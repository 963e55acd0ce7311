// Derived static compressions and the warnings built on them (grancyl/scene_warnings.hpp):
// closed forms for the bed's depth and the compressions, which settings warn, and that a
// blow-up caused by a soft k_n names k_n rather than the time step.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "grancyl/fill.hpp"
#include "grancyl/scene_warnings.hpp"
#include "grancyl/simulation.hpp"
#include "sim_helpers.hpp"

using namespace grancyl;

namespace {

bool has_warning(const Scene& s, const std::string& field, const std::string& words) {
  for (const auto& w : scene_warnings(s, derive(s)))
    if (w.field == field && w.text.find(words) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(SegmentDepth, InvertsTheSegmentArea) {
  EXPECT_DOUBLE_EQ(segment_depth(29, 0), 0);
  EXPECT_DOUBLE_EQ(segment_depth(29, 1), 29);
  EXPECT_NEAR(segment_depth(29, 0.5), 14.5, 1e-12);  // half full: the bed reaches the axis
  // The area of a segment of depth h, from the chord's half-angle a = acos(1 - 2h/D):
  // (2a - sin 2a) / 2 pi of the circle; an independent formula for the inverse.
  for (double f : {0.01, 0.1, 0.3, 0.7, 0.95}) {
    const double h = segment_depth(29, f);
    const double a = std::acos(1 - 2 * h / 29);
    EXPECT_NEAR((2 * a - std::sin(2 * a)) / (2 * std::numbers::pi), f, 1e-12) << f;
  }
}

TEST(DerivedCompression, MatchesItsClosedForms) {
  Scene s = default_scene();  // run E's drum: D = 30, b = 1.8, k_n = 1000, g = 5
  s.fill.n.reset();
  s.fill.rho = 0.3;
  const auto q = derive(s);
  // rho / kBedPacking = 0.5 to within N's rounding: the bed fills half the bore (D - 1 = 29).
  EXPECT_NEAR(q.bed_depth, 14.5, 0.01);
  EXPECT_NEAR(q.base_compression, q.bed_depth * 5.0 / 1000.0, 1e-15);
  // The paper: "at the base of a static column of 10 small particles the overlap will be 5%";
  // run E's bed is about 14.5 grains deep, hence 7 %.
  EXPECT_NEAR(q.base_compression, 0.0725, 0.0005);
  const double d_s = kSmallDiameter;
  EXPECT_NEAR(q.weight_compression, std::pow(1.8 * d_s, 3) * 5.0 / 1000.0 / d_s, 1e-15);
  // b < 1: the "big" species is the smaller; the heavier grain is a small one, and the
  // smaller diameter b d_s.
  s.fill.b = 0.5;
  EXPECT_NEAR(derive(s).weight_compression, std::pow(d_s, 3) * 5.0 / 1000.0 / (0.5 * d_s), 1e-15);
  // One species alone: its own weight and diameter (b = 4 with no big grains warned of the
  // big grains' 40 % once).
  s.fill.b = 4;
  s.fill.big_fraction = 0;
  EXPECT_NEAR(derive(s).weight_compression, std::pow(d_s, 3) * 5.0 / 1000.0 / d_s, 1e-15);
  EXPECT_FALSE(has_warning(s, "forces.k_n", "heavier grains"));
  s.fill.big_fraction = 1;
  EXPECT_NEAR(derive(s).weight_compression, std::pow(4 * d_s, 3) * 5.0 / 1000.0 / (4 * d_s), 1e-12);
  s.fill.big_fraction.reset();
  s.gravity = 0;
  EXPECT_EQ(derive(s).base_compression, 0);
  EXPECT_EQ(derive(s).weight_compression, 0);
}

TEST(DerivedTiming, AOneSpeciesFillTimesItsOwnGrains) {
  // big_fraction = 1: no small grain, so the lightest pair is two big ones, b (d_s - 0.2).
  Scene s = default_scene();
  s.fill.big_fraction = 1;
  EXPECT_NEAR(derive(s).smallest_diameter, 1.8 * (kSmallDiameter - kDiameterSpread), 1e-15);
  s.fill.big_fraction = 0;
  s.fill.b = 0.5;  // no "big" (here smaller) grain: the small ones
  EXPECT_NEAR(derive(s).smallest_diameter, kSmallDiameter - kDiameterSpread, 1e-15);
  s.fill.big_fraction.reset();
  EXPECT_NEAR(derive(s).smallest_diameter, 0.5 * (kSmallDiameter - kDiameterSpread), 1e-15);
  s.fill.big_fraction = 0.001;  // 0.1 of 100 grains rounds to none
  s.fill.n = 100;
  EXPECT_NEAR(derive(s).smallest_diameter, kSmallDiameter - kDiameterSpread, 1e-15);
}

TEST(SceneWarnings, TheTableIDefaultsWarnOfNothing) {
  EXPECT_TRUE(scene_warnings(default_scene(), derive(default_scene())).empty());
}

TEST(SceneWarnings, EachRiskNamesTheSettingToChange) {
  Scene s = default_scene();
  s.dt = 0.05;  // t_c = 0.063 for k_n = 1000
  EXPECT_TRUE(has_warning(s, "dt", "fewer than 10 steps"));
  s = default_scene();
  s.drum.omega = 1.0;  // Fr = 3
  EXPECT_TRUE(has_warning(s, "drum.omega", "Froude"));
  s.gravity = 0;  // Fr infinite: named as the missing gravity, not as a number
  EXPECT_TRUE(has_warning(s, "gravity", "Froude number infinite"));
  EXPECT_FALSE(has_warning(s, "drum.omega", "Froude"));
  // A blow-up's hint names what makes runs blow up, not the regime.
  EXPECT_EQ(blow_up_hint(s).find("gravity"), std::string::npos) << blow_up_hint(s);
  EXPECT_NE(blow_up_hint(s).find("dt = "), std::string::npos) << blow_up_hint(s);
  s.drum.omega = 0;  // nothing turns: Fr = 0, not 0/0
  EXPECT_EQ(derive(s).froude, 0.0);
  EXPECT_FALSE(has_warning(s, "gravity", "Froude"));
  s = default_scene();
  s.force.k_n = 200;  // base compressed by 14.5 * 5 / 200 = 36 %
  EXPECT_TRUE(has_warning(s, "forces.k_n", "soft for this bed"));
  EXPECT_FALSE(has_warning(s, "forces.k_n", "heavier grains"));
  s = default_scene();
  s.fill.b = 4.0;  // (4 d_s)^3 g / k_n = 0.45, 40 % of d_s
  EXPECT_TRUE(has_warning(s, "forces.k_n", "heavier grains"));
  s.fill.b = 3.0;  // 17 %: below the threshold
  EXPECT_FALSE(has_warning(s, "forces.k_n", "heavier grains"));
}

TEST(SceneWarnings, LatticeSettingsAParticleListIgnoresAreNamed) {
  Scene s = default_scene();
  s.fill.initial = InitialState::kParticleList;
  s.fill.n.reset();
  s.fill.particles.resize(3);
  s.fill.particles[1].species = kBig;
  EXPECT_FALSE(has_warning(s, "fill.seed", "not used"));  // defaults: nothing to say
  s.fill.seed = 7;
  s.fill.initial_speed = 0.5;
  s.fill.blocks = 4;
  EXPECT_TRUE(has_warning(s, "fill.seed", "not used: the [[particles]] list"));
  EXPECT_TRUE(has_warning(s, "fill.initial_speed", "not used"));
  EXPECT_TRUE(has_warning(s, "fill.blocks", "not used"));
  EXPECT_FALSE(has_warning(s, "fill.big_fraction", "not used"));
  s.fill.big_fraction = 0.3;
  EXPECT_TRUE(has_warning(s, "fill.big_fraction", "not used: the [[particles]] list gives"));
  s.fill.initial = InitialState::kFromFile;
  EXPECT_TRUE(has_warning(s, "fill.seed", "not used: fill.from_file"));
  s.fill.initial = InitialState::kMixed;  // a lattice fill uses them all
  s.fill.n = 1000;
  EXPECT_FALSE(has_warning(s, "fill.big_fraction", "not used"));
  EXPECT_FALSE(has_warning(s, "fill.seed", "not used"));
  EXPECT_FALSE(has_warning(s, "fill.blocks", "not used"));
}

TEST(SceneWarnings, AFillOfOneSpeciesSaysTheMeasuresReadZero) {
  Scene s = default_scene();
  s.fill.n = 20;
  s.fill.b = 4.0;  // 20 / (1 + 64) = 0.31 big grains round to none
  EXPECT_TRUE(
      has_warning(s, "fill.n", "no big grains (0 of N = 20 are big, big fraction 0.01538)"));
  EXPECT_TRUE(has_warning(s, "fill.n", "S_a and S_r compare the two species"));
  // A blow-up's hint leaves it out: it is not a cause.
  EXPECT_EQ(blow_up_hint(s).find("no big grains"), std::string::npos) << blow_up_hint(s);
  s.fill.b = 1.8;
  s.fill.big_fraction = 1.0;
  EXPECT_TRUE(has_warning(s, "fill.big_fraction", "no small grains (20 of N = 20 are big"));
  s.fill.big_fraction = 0.5;
  EXPECT_FALSE(has_warning(s, "fill.big_fraction", "grains ("));
  s.fill.initial = InitialState::kParticleList;
  s.fill.n.reset();
  s.fill.big_fraction.reset();
  s.fill.particles.resize(3);
  EXPECT_TRUE(has_warning(s, "particles", "no big grains (0 of N = 3 are big)"));
  s.fill.particles[1].species = kBig;
  EXPECT_FALSE(has_warning(s, "particles", "no big grains"));
  // A start from a file (as `grancyl validate` and `run` derive it, from the loaded grains):
  // named as the file, not as fill.n, which such a scene may not set.
  s.fill.particles[1].species = kSmall;
  Scene from_file = s;
  from_file.fill.initial = InitialState::kFromFile;
  from_file.fill.particles.clear();
  bool named = false;
  for (const auto& w : scene_warnings(from_file, derive(s)))
    named = named || (w.field == "fill.from_file" &&
                      w.text.find("no big grains (0 of N = 3") != std::string::npos);
  EXPECT_TRUE(named);
}

TEST(DerivedCounts, AParticleListCountsItsOwnBigGrains) {
  Scene s = default_scene();
  s.fill.initial = InitialState::kParticleList;
  s.fill.n.reset();
  s.fill.particles.resize(4);
  s.fill.particles[2].species = kBig;
  const auto q = derive(s);
  EXPECT_EQ(q.n, 4);
  EXPECT_EQ(q.n_big, 1);  // the equal-volume rule, round(4 x 0.146), also gives 1 ...
  EXPECT_EQ(q.n_small, 3);
  EXPECT_DOUBLE_EQ(q.big_fraction, 0.25);
  for (auto& p : s.fill.particles) p.species = kBig;
  EXPECT_EQ(derive(s).n_big, 4);  // ... but not 4
}

TEST(SceneWarnings, ABlowUpFromASoftSpringNamesTheSpring) {
  // k_n = 100 in a half-full D = 30 drum: the resting bed's base alone would be compressed by
  // 14.5 * 5 / 100 = 72 % of a diameter, past the 50 % blow-up bound, so the settling bed must
  // blow up, at a dt that resolves its collisions (t_c = 0.2, 40 steps).
  Scene s = default_scene();
  s.fill.n.reset();
  s.fill.rho = 0.3;
  s.drum.length = 4;
  s.force.k_n = 100;
  s.threads = 1;
  ASSERT_LT(derive(s).dt_over_collision_time, 0.1);
  Simulation sim(s);
  try {
    sim.run(6000);
    FAIL() << "no blow-up: the bed held at k_n = 100";
  } catch (const SimulationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("forces.k_n: k_n = 100 is soft for this bed"), std::string::npos) << what;
    EXPECT_EQ(what.find("dt = "), std::string::npos) << what;  // the time step is not blamed
  }
}

// The time-step checks take the lightest grain the run really holds. Closed form of the linear
// spring-dashpot (f = -k_n x - gamma_n v on the reduced mass m/2): the contact lasts
// pi / sqrt(k_n / (m/2) - (gamma_n / m)^2).
TEST(DerivedTiming, TheLightestGrainSetsTheCollisionTime) {
  auto half_period = [](double k, double gamma, double m) {
    const double mu = 0.5 * m;
    return std::numbers::pi / std::sqrt(k / mu - std::pow(gamma / (2 * mu), 2));
  };
  Scene s = default_scene();  // b = 1.8: the small species is the lighter
  const double d_lo = kSmallDiameter - kDiameterSpread;
  EXPECT_DOUBLE_EQ(derive(s).smallest_diameter, d_lo);
  EXPECT_NEAR(derive(s).collision_time, half_period(1000, 5, std::pow(d_lo, 3)), 1e-12);
  // b = 0.5: the "big" species is the smaller, its lightest grain 0.5 (d_s - 0.2) = 0.461
  // across with a contact of t_c = 0.0236, so dt = 0.005 is 0.21 t_c and must warn.
  s.fill.b = 0.5;
  const auto q = derive(s);
  EXPECT_DOUBLE_EQ(q.smallest_diameter, 0.5 * d_lo);
  EXPECT_NEAR(q.collision_time, half_period(1000, 5, std::pow(0.5 * d_lo, 3)), 1e-12);
  EXPECT_NEAR(q.collision_time, 0.0236, 0.0001);
  EXPECT_TRUE(has_warning(s, "dt", "fewer than 10 steps"));
  // A particle list: its own smallest grain.
  s = default_scene();
  s.fill.initial = InitialState::kParticleList;
  s.fill.n.reset();
  s.fill.particles.resize(3);
  s.fill.particles[0].diameter = 1.0;
  s.fill.particles[1].diameter = 0.3;
  s.fill.particles[2].diameter = 2.0;
  EXPECT_DOUBLE_EQ(derive(s).smallest_diameter, 0.3);
  EXPECT_NEAR(derive(s).collision_time, half_period(1000, 5, 0.027), 1e-12);
}

// A stuck contact's slip under f_g = -k_g u: each grain adds 1/m + (d/2)^2 / (m d^2 / 10) =
// 3.5/m to its inverse mass, so omega_t = sqrt(7 k_g / m) for a pair and sqrt(3.5 k_g_wall / m)
// on the wall. The defaults give 0.33 per step (no warning); k_g = 2000 gives 0.67.
TEST(DerivedTiming, TheTangentialSpringIsResolvedToo) {
  Scene s = default_scene();
  const double m = std::pow(kSmallDiameter - kDiameterSpread, 3);
  EXPECT_NEAR(derive(s).tangential_omega_dt, std::sqrt(7 * 500 / m) * 0.005, 1e-12);
  EXPECT_NEAR(derive(s).tangential_omega_dt, 0.334, 0.001);
  EXPECT_FALSE(has_warning(s, "forces.k_g", "tangential spring"));
  s.force.k_g = 2000;
  EXPECT_NEAR(derive(s).tangential_omega_dt, std::sqrt(7 * 2000 / m) * 0.005, 1e-12);
  EXPECT_TRUE(has_warning(s, "forces.k_g", "tangential spring"));
  // pi / 0.668 = 4.7 steps per half period, said as such.
  EXPECT_TRUE(has_warning(s, "forces.k_g", ": 4.7 steps per half period"));
  s = default_scene();
  s.force.k_g_wall = 5000;  // the wall's grain alone: 3.5 k_g_wall / m
  EXPECT_NEAR(derive(s).tangential_omega_dt, std::sqrt(3.5 * 5000 / m) * 0.005, 1e-12);
  EXPECT_TRUE(has_warning(s, "forces.k_g_wall", "tangential spring"));
  s.force.tangential_spring = false;
  EXPECT_EQ(derive(s).tangential_omega_dt, 0);
  EXPECT_FALSE(has_warning(s, "forces.k_g_wall", "tangential spring"));
}

// Explicit damping: v changes by -gamma_n v dt / m_eff a step, unstable past 2 whatever k_n.
// The defaults: 5 x 0.005 / (m / 2) = 0.064, m the lightest grain's (d = d_s - 0.2).
TEST(DerivedTiming, StrongNormalDampingIsResolvedToo) {
  Scene s = default_scene();
  const double m = std::pow(kSmallDiameter - kDiameterSpread, 3);
  EXPECT_NEAR(derive(s).damping_dt, 5 * 0.005 / (0.5 * m), 1e-12);
  EXPECT_FALSE(has_warning(s, "forces.gamma_n", "damping"));
  s.force.gamma_n = 100;  // overdamped (critical at 2 sqrt(1000 m / 2) = 39.6): t_c infinite
  EXPECT_TRUE(std::isinf(derive(s).collision_time));
  EXPECT_NEAR(derive(s).damping_dt, 100 * 0.005 / (0.5 * m), 1e-12);
  EXPECT_TRUE(has_warning(s, "forces.gamma_n", "= 1.27, where leapfrog's explicit damping"));
  EXPECT_TRUE(has_warning(s, "forces.gamma_n", "critical damping at gamma_n = 39.6"));
  s.dt = 0.002;  // 0.51: resolved
  EXPECT_FALSE(has_warning(s, "forces.gamma_n", "damping"));
  s.dt = 0.005;
  s.force.normal_damping = false;
  EXPECT_EQ(derive(s).damping_dt, 0);
  EXPECT_FALSE(has_warning(s, "forces.gamma_n", "damping"));
}

TEST(SceneWarnings, ABlowUpFromStrongDampingNamesTheDamping) {
  // gamma_n = 200 at dt = 0.005: damping step 2.55 for the lightest pair, past leapfrog's
  // limit of 2, so colliding grains gain speed from the damping and the bed blows up.
  Scene s = grancyl::testing::growing_drum();
  s.force.gamma_n = 200;
  Simulation sim(s);
  try {
    sim.run(2000);
    FAIL() << "no blow-up at gamma_n = 200";
  } catch (const SimulationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("forces.gamma_n: gamma_n = 200"), std::string::npos) << what;
  }
}

// The paper's units: g = 5 MD units is 9.81 m/s^2 (rounded to 10^4 mm/s^2), so
// T_MD = sqrt(g_MD L_MD / 10^4) s. At g = 5 that is the paper's 1e-2 sqrt(5 L_MD) (3 mm: 0.0387 s,
// Omega = 0.1 is "25 rpm"); at g = 2.5 the same grains give 0.0274 s and 34.9 rpm.
TEST(DerivedUnits, TheTimeUnitFollowsGravity) {
  Scene s = default_scene();
  s.drum.omega = 0.1;
  auto q = derive(s, 3.0);
  ASSERT_TRUE(q.time_unit_s);
  EXPECT_NEAR(*q.time_unit_s, 1e-2 * std::sqrt(15.0), 1e-15);
  EXPECT_NEAR(*q.rpm, 24.7, 0.05);
  s.gravity = 2.5;
  q = derive(s, 3.0);
  EXPECT_NEAR(*q.time_unit_s, std::sqrt(2.5 * 3.0 / 1e4), 1e-15);
  EXPECT_NEAR(*q.rpm, 0.1 / (2 * std::numbers::pi * std::sqrt(7.5e-4)) * 60, 1e-9);
  EXPECT_NEAR(*q.rpm, 34.9, 0.05);
  s.gravity = 0;
  EXPECT_FALSE(derive(s, 3.0).time_unit_s);
}
