// The curved wall as a lattice of fixed grains (drum.wall = "grains"): its geometry against
// brute force, one contact against the pair law written out, the geometric grip of a hollow
// against its static closed form, and bitwise determinism across threads and restarts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "grancyl/simulation.hpp"
#include "sim_helpers.hpp"
#include "wall_lattice.hpp"

using namespace grancyl;
using grancyl::testing::grain;
using grancyl::testing::particle_scene;
using grancyl::testing::same_state;

namespace {

constexpr double kPi = std::numbers::pi;

Scene lattice_scene(std::vector<ParticleSpec> ps, double D = 30, double L = 30) {
  Scene s = particle_scene(std::move(ps), D, L);
  s.drum.wall = WallKind::kGrains;
  s.force.k_g_wall = 0;
  return s;
}

struct Centre {
  double x, y, z;
};

// Every lattice grain, enumerated directly: ring l at z = (l + 1/2) dz, azimuth angle + k dphi.
std::vector<Centre> near_by_brute_force(const detail::WallLattice& w, double x, double y, double z,
                                        double reach, double angle) {
  std::vector<Centre> out;
  const long images = w.periodic ? 1 : 0;
  for (long l = -images * w.n_z; l < (1 + images) * w.n_z; ++l)
    for (long k = 0; k < w.n_phi; ++k) {
      const double a = angle + static_cast<double>(k) * w.dphi;
      const Centre c{w.R * std::cos(a), w.R * std::sin(a), (static_cast<double>(l) + 0.5) * w.dz};
      if (std::hypot(x - c.x, y - c.y, z - c.z) < reach) out.push_back(c);
    }
  return out;
}

}  // namespace

TEST(WallLattice, FindsExactlyTheLatticeGrainsWithinReach) {
  // Random points near the wall, random wall angles (many turns), both axial boundary kinds.
  std::uint64_t h = 99;
  auto rnd = [&h] {
    h = h * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(h >> 11) * 0x1.0p-53;
  };
  // Lattice grains of the small grains' size, smaller and larger.
  for (const double d_w : {kSmallDiameter, 0.6, 2.0})
    for (bool periodic : {false, true}) {
      SCOPED_TRACE("d_w " + std::to_string(d_w) + (periodic ? " periodic" : " capped"));
      const auto w = detail::WallLattice::make(15.0, 30.0, d_w, periodic);
      EXPECT_NEAR(w.R * w.dphi, d_w, 0.02 * d_w);  // arc spacing close to d_w
      EXPECT_NEAR(w.dz, d_w, 0.02 * d_w);
      int total = 0;
      for (int t = 0; t < 400; ++t) {
        const double rho = 15.0 - 2.2 * rnd(), phi = 2 * kPi * rnd();
        const double z = periodic ? 30.0 * rnd() : 0.5 + 29.0 * rnd();
        const double reach = (0.9 + 0.8 * rnd()) * std::max(1.0, d_w);
        const double angle = 200.0 * (rnd() - 0.5);
        const double x = rho * std::cos(phi), y = rho * std::sin(phi);
        std::vector<Centre> found;
        w.for_each_near(
            x, y, z, reach, angle, [&](double bx, double by, double bz, std::uint32_t site) {
              found.push_back({bx, by, bz});
              // The site names the lattice grain: ring and azimuth index give back its
              // centre.
              const double a = angle + static_cast<double>(site % w.n_phi) * w.dphi;
              EXPECT_NEAR(w.R * std::cos(a), bx, 1e-9);
              EXPECT_NEAR(w.R * std::sin(a), by, 1e-9);
              const double ring_z = (static_cast<double>(site / w.n_phi) + 0.5) * w.dz;
              EXPECT_NEAR(std::remainder(ring_z - bz, periodic ? 30.0 : 1e9), 0.0, 1e-9);
            });
        const auto want = near_by_brute_force(w, x, y, z, reach, angle);
        ASSERT_EQ(found.size(), want.size()) << "point " << t;
        for (const auto& c : want) {
          bool match = false;  // the incremental rotation agrees with cos/sin to rounding
          for (const auto& f : found)
            match = match || std::hypot(f.x - c.x, f.y - c.y, f.z - c.z) < 1e-9;
          EXPECT_TRUE(match) << "point " << t;
        }
        total += static_cast<int>(want.size());
      }
      EXPECT_GT(total, 300);  // the sample did reach the wall
    }
}

namespace {

// A grain straight inside the lattice grain at azimuth 0 of ring l touches only that one
// (its neighbours are more than d_w away sideways). Eqs. (1)-(5) written out, with the
// lattice grain moving at Omega z x r_k and spinning at Omega; the forces at t = 0 saw one
// step's slip u = v_s dt when the wall has its spring. The wall's coefficients differ per
// species, so a grain given the other species' (or the pair table's) is seen.
void expect_one_contact_is_the_pair_law(double k_g_wall, double d_w = kSmallDiameter,
                                        double d = 1.0, Species c = kSmall) {
  SCOPED_TRACE("k_g_wall " + std::to_string(k_g_wall) + " d_w " + std::to_string(d_w) + " d " +
               std::to_string(d) + " species " + std::to_string(c));
  const double R = 15, W = 0.3;
  Scene s = lattice_scene({});
  s.drum.omega = W;
  s.drum.wall_grain_diameter = d_w;
  s.force.k_g_wall = k_g_wall;
  s.force.gamma_s_wall = {{3.0, 7.0}};
  s.force.mu_wall = {{0.2, 0.4}};
  const auto lat = detail::WallLattice::make(R, s.drum.length, s.drum.wall_grain_diameter, false);
  const double zb = (13 + 0.5) * lat.dz;
  const double dist = 0.97 * 0.5 * (d + lat.d_w);  // overlap 3 % of the contact distance
  auto a = grain(R - dist, 0.0, zb + 0.05 * lat.d_w, d, c);
  a.v = {-0.4, 0.7, 0.2};
  a.w = {0.5, -1.0, 2.0};
  s.fill.particles = {a};
  Simulation sim(s);  // forces at t = 0, wall angle 0
  const auto& p = sim.particles();

  const double dw = lat.d_w, dij = 0.5 * (d + dw);
  const double r[3] = {a.r[0] - R, a.r[1], a.r[2] - zb};
  const double rn = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  ASSERT_LT(rn, dij);
  const double n[3] = {r[0] / rn, r[1] / rn, r[2] / rn};
  const double vk[3] = {0.0, W * R, 0.0};  // Omega z x (R, 0, zb)
  const double v[3] = {a.v[0] - vk[0], a.v[1] - vk[1], a.v[2] - vk[2]};
  const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  const double fn = s.force.k_n * (dij - rn) - s.force.gamma_n * vn;
  // wbar = (d w_i + d_w Omega z) / (d + d_w); v_s = v - (v.n) n - wbar x r.
  const double wb[3] = {d * a.w[0] / (d + dw), d * a.w[1] / (d + dw),
                        (d * a.w[2] + dw * W) / (d + dw)};
  const double wxr[3] = {wb[1] * r[2] - wb[2] * r[1], wb[2] * r[0] - wb[0] * r[2],
                         wb[0] * r[1] - wb[1] * r[0]};
  double vs[3], vs2 = 0;
  for (int c = 0; c < 3; ++c) {
    vs[c] = v[c] - vn * n[c] - wxr[c];
    vs2 += vs[c] * vs[c];
  }
  const double vsm = std::sqrt(vs2);
  const double fs = std::min(s.force.gamma_s_wall[c] * vsm, s.force.mu_wall[c] * std::abs(fn));
  // f_g = -k_g u with u = v_s dt, its magnitude capped by mu |f_n| on its own.
  const double cap = s.force.mu_wall[c] * std::abs(fn);
  const double fg = std::min(k_g_wall * s.dt * vsm, cap);
  ASSERT_LT(s.dt * vsm, s.force.u_reset);
  double f[3], ft[3];
  for (int c = 0; c < 3; ++c) {
    ft[c] = -(fs + fg) * vs[c] / vsm;
    f[c] = fn * n[c] + ft[c];
  }
  const double lever = d / (d + dw);
  const double tau[3] = {-lever * (r[1] * ft[2] - r[2] * ft[1]),
                         -lever * (r[2] * ft[0] - r[0] * ft[2]),
                         -lever * (r[0] * ft[1] - r[1] * ft[0])};
  const double tol = 1e-12 * std::abs(fn);
  EXPECT_NEAR(p.fx[0], f[0], tol);
  EXPECT_NEAR(p.fy[0], f[1], tol);
  EXPECT_NEAR(p.fz[0], f[2], tol);
  EXPECT_NEAR(p.tx[0], tau[0], tol);
  EXPECT_NEAR(p.ty[0], tau[1], tol);
  EXPECT_NEAR(p.tz[0], tau[2], tol);
  const auto saved = sim.save_state();
  if (k_g_wall > 0) {
    ASSERT_EQ(saved.wall_contacts.size(), 1u);
    EXPECT_EQ(saved.wall_contacts[0].site, 13u * lat.n_phi);  // ring 13, azimuth 0
    EXPECT_NEAR(saved.wall_contacts[0].ux, s.dt * vs[0], 1e-15);
  } else {
    EXPECT_TRUE(saved.wall_contacts.empty());
  }
}

}  // namespace

TEST(WallGrains, OneContactIsThePairLawWithAGrainMovingWithTheWall) {
  expect_one_contact_is_the_pair_law(0.0);
  expect_one_contact_is_the_pair_law(500.0);
  // Lattice grains smaller and larger than the small grains, and a big grain.
  expect_one_contact_is_the_pair_law(500.0, 0.6);
  expect_one_contact_is_the_pair_law(500.0, 2.0);
  expect_one_contact_is_the_pair_law(500.0, kSmallDiameter, 1.8, kBig);
  expect_one_contact_is_the_pair_law(0.0, 2.0, 1.8, kBig);
}

TEST(WallGrains, AGrowingGrainsTorqueArmIsItsPresentRadius) {
  // While a dense start grows (grow < 1) a grain's contact with a lattice grain is at
  // (grow d + d_w) / 2 and its torque arm is its present radius: tau = -lever r x f_t with
  // lever = grow d / (grow d + d_w), the lattice grain not growing. f_t is what the total force
  // has beside its component along r (one contact, no gravity, no caps near).
  const double R = 15, d = 1.0, W = 0.3, g = 0.8;
  Scene s = lattice_scene({});
  s.drum.omega = W;
  s.gravity = 0;
  const auto lat = detail::WallLattice::make(R, s.drum.length, s.drum.wall_grain_diameter, false);
  const double zb = (13 + 0.5) * lat.dz, dw = lat.d_w;
  auto a = grain(R - 0.97 * 0.5 * (g * d + dw), 0.0, zb + 0.05, d);
  a.v = {-0.1, 0.5, 0.1};
  a.w = {0.5, -1.0, 2.0};
  s.fill.particles = {a};
  SimulationState state = Simulation(s).save_state();
  state.grow = g;
  Simulation sim(s, std::move(state));
  sim.run(1);
  const double grown = sim.save_state().grow;
  ASSERT_GT(grown, g);
  ASSERT_LT(grown, 1.0);
  const auto& p = sim.particles();
  const double dij = 0.5 * (grown * d + dw);
  const auto near = near_by_brute_force(lat, p.x[0], p.y[0], p.z[0], dij, W * s.dt);
  ASSERT_EQ(near.size(), 1u);
  const double r[3] = {p.x[0] - near[0].x, p.y[0] - near[0].y, p.z[0] - near[0].z};
  const double rn = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  const double f[3] = {p.fx[0], p.fy[0], p.fz[0]};
  const double fr = (f[0] * r[0] + f[1] * r[1] + f[2] * r[2]) / (rn * rn);
  const double ft[3] = {f[0] - fr * r[0], f[1] - fr * r[1], f[2] - fr * r[2]};
  ASSERT_GT(std::hypot(ft[0], ft[1], ft[2]), 1e-3 * std::abs(fr * rn));  // friction acts
  const double lever = grown * d / (grown * d + dw);
  const double tau[3] = {-lever * (r[1] * ft[2] - r[2] * ft[1]),
                         -lever * (r[2] * ft[0] - r[0] * ft[2]),
                         -lever * (r[0] * ft[1] - r[1] * ft[0])};
  const double tol = 1e-12 * std::hypot(f[0], f[1], f[2]);
  EXPECT_NEAR(p.tx[0], tau[0], tol);
  EXPECT_NEAR(p.ty[0], tau[1], tol);
  EXPECT_NEAR(p.tz[0], tau[2], tol);
}

namespace {

// Largest azimuth (degrees from the bottom, towards the rising side) a grain reaches in a
// slowly turning drum with no tangential force at the wall at all.
double highest_azimuth(WallKind wall, double k_g_wall = 0.0) {
  const double R = 15, d = 1.0;
  Scene s = lattice_scene({grain(0.0, -(R - 0.75), 15.3, d)});
  s.drum.wall = wall;
  s.gravity = 5;
  s.drum.omega = 0.02;                   // wall speed 0.3: quasi-static against the hollow's rise
  s.force.wall_friction = k_g_wall > 0;  // then only f_g: no f_s at the wall
  s.force.k_g_wall = k_g_wall;
  s.force.gamma_s_wall = {0.0, 0.0};
  s.force.mu_wall = {0.5, 0.5};
  Simulation sim(s);
  double top = 0;
  for (int k = 0; k < 60000; ++k) {  // 0.19 revolutions
    sim.step();
    const auto& p = sim.particles();
    top = std::max(top, std::atan2(p.x[0], -p.y[0]) * 180 / kPi);
  }
  return top;
}

}  // namespace

TEST(WallGrains, AHollowCarriesAFrictionlessGrainUpToItsStaticHoldAngle) {
  // Without any tangential wall force the image wall cannot lift a grain: it stays at the
  // bottom. The lattice lifts it in its hollow until gravity's pull along the wall exceeds
  // what the two trailing lattice grains' normals can hold: tan(phi) = (a_phi / 2) / h, with
  // h = sqrt(d_c^2 - (a_phi/2)^2 - (a_z/2)^2) the grain's height over the lattice plane and
  // d_c = (d + d_w) / 2 (rigid contacts, flat lattice). The wall's curvature tilts the
  // trailing pair by a_phi / (2 R) (2 degrees) and the weight squeezes the contacts, so the
  // engine may differ from this closed form by up to 3 degrees.
  EXPECT_LT(highest_azimuth(WallKind::kImage), 0.5);
  const auto lat = detail::WallLattice::make(15, 30, kSmallDiameter, false);
  const double dc = 0.5 * (1.0 + lat.d_w), ap = 15 * lat.dphi, az = lat.dz;
  const double h = std::sqrt(dc * dc - 0.25 * ap * ap - 0.25 * az * az);
  const double hold = std::atan2(0.5 * ap, h) * 180 / kPi;
  const double top = highest_azimuth(WallKind::kGrains);
  EXPECT_NEAR(top, hold, 3.0) << "closed form " << hold << " degrees";
  // Friction at the lattice contacts (the wall's spring f_g, mu 0.5) does not raise it: the
  // grain leaves the hollow by rolling over the trailing pair, without slip at those contacts.
  EXPECT_NEAR(highest_azimuth(WallKind::kGrains, 500.0), hold, 3.0);
}

namespace {

// A small drum on the lattice wall with the wall's spring (k_g_wall = k_g = 500).
Scene lattice_drum(int threads) {
  Scene s = default_scene();
  s.drum.diameter = 14;
  s.drum.length = 12;
  s.drum.wall = WallKind::kGrains;
  s.fill.n = 900;
  s.threads = threads;
  return s;
}

}  // namespace

TEST(WallGrains, SameBitsForAnyThreadCountAndAcrossARestart) {
  Simulation one(lattice_drum(1)), two(lattice_drum(2));
  one.run(3000);
  two.run(3000);
  EXPECT_TRUE(same_state(one, two));
  Simulation first(lattice_drum(2));
  first.run(1500);
  SimulationState saved = first.save_state();
  EXPECT_NEAR(saved.wall_angle, 0.2 * 1500 * 0.005, 1e-9);  // Omega t
  ASSERT_GT(saved.wall_contacts.size(), 50u);
  Simulation resumed(lattice_drum(2), std::move(saved));
  resumed.run(1500);
  EXPECT_TRUE(same_state(one, resumed));
  // The lattice does something: the same bed on the image wall goes elsewhere.
  Scene image = lattice_drum(1);
  image.drum.wall = WallKind::kImage;
  Simulation other(image);
  other.run(3000);
  EXPECT_FALSE(same_state(one, other));
}

TEST(WallGrains, SlipsStayWithTheirGrainAndLatticeGrainAcrossRebuilds) {
  // Rebuilds re-sort the grains; each kept slip must still belong to a grain that touches
  // the lattice grain its site names (or did a step ago: within one step's travel).
  Simulation sim(lattice_drum(2));
  sim.run(2000);
  const auto after_growth = sim.neighbour_stats().wall_backstop_contacts;
  sim.run(2000);
  ASSERT_GT(sim.neighbour_stats().rebuilds, 10);
  const auto st = sim.save_state();
  const auto& p = sim.particles();
  const Scene sc = lattice_drum(2);
  const auto lat = detail::WallLattice::make(7.0, 12.0, sc.drum.wall_grain_diameter, false);
  std::vector<std::size_t> index(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) index[p.id[i]] = i;
  ASSERT_GT(st.wall_contacts.size(), 50u);
  for (const auto& c : st.wall_contacts) {
    const std::size_t i = index[c.id];
    const double a = st.wall_angle + static_cast<double>(c.site % lat.n_phi) * lat.dphi;
    const double bz = (static_cast<double>(c.site / lat.n_phi) + 0.5) * lat.dz;
    const double gap =
        std::hypot(p.x[i] - lat.R * std::cos(a), p.y[i] - lat.R * std::sin(a), p.z[i] - bz);
    EXPECT_LT(gap, 0.5 * (p.diameter[i] + lat.d_w) + 0.05)
        << "grain " << c.id << " site " << c.site;
  }
  EXPECT_EQ(sim.neighbour_stats().wall_slot_overflows, 0);
  // The backstop only catches grains that are still growing (or just grown out of a hole).
  EXPECT_EQ(sim.neighbour_stats().wall_backstop_contacts, after_growth)
      << after_growth << " before";
}

TEST(WallGrains, TheEndCapsHoldBigGrainsAsWithTheImageWall) {
  // The caps are smooth flat walls whatever the curved wall is: a big grain (d = 2) resting
  // 0.03 into a cap feels f_v = k_n 0.03 there on either wall. Once the cap contacts were
  // looked for within the lattice's reach (d + d_w) / 2 + skin = 1.46 + 0.4 < 1.97 instead of
  // d + skin, and such a grain felt nothing.
  for (const WallKind wall : {WallKind::kImage, WallKind::kGrains}) {
    for (const double z : {1.97, 30 - 1.97}) {
      Scene s = lattice_scene({grain(0.0, 0.0, z, 2.0, kBig)});
      s.drum.wall = wall;
      const Simulation sim(s);
      const double expected = s.force.k_n * 0.03 * (z < 15 ? 1 : -1);
      EXPECT_NEAR(sim.particles().fz[0], expected, 1e-9 * s.force.k_n)
          << (wall == WallKind::kGrains ? "grains" : "image") << ", z = " << z;
    }
  }
}

TEST(WallGrains, PotentialEnergyCountsTheLatticeContacts) {
  // Elastic (gamma_n = 0), frictionless, no gravity: one grain in contact with the lattice.
  // Its potential energy is 1/2 k_n (d_ij - r)^2 summed over the lattice grains it touches
  // (computed here by brute force), not the image wall's 1/2 k_n (d - gap)^2; and one resting
  // in a hollow out of contact has none.
  const double R = 15, d = 1.0;
  Scene s = lattice_scene({});
  const auto lat = detail::WallLattice::make(R, s.drum.length, s.drum.wall_grain_diameter, false);
  const double dij = 0.5 * (d + lat.d_w), zb = (13 + 0.5) * lat.dz;
  for (const double depth : {0.98, 1.05}) {  // just in contact, and clear of it
    s.fill.particles = {grain(R - depth * dij, 0.0, zb, d)};
    const Simulation sim(s);
    const auto& p = sim.particles();
    double expected = 0;
    for (const auto& b : near_by_brute_force(lat, p.x[0], p.y[0], p.z[0], dij, 0.0)) {
      const double r = std::hypot(p.x[0] - b.x, p.y[0] - b.y, p.z[0] - b.z);
      expected += 0.5 * s.force.k_n * (dij - r) * (dij - r);
    }
    EXPECT_NEAR(sim.potential_energy(), expected, 1e-12 * s.force.k_n) << "depth " << depth;
    if (depth > 1) {
      EXPECT_EQ(sim.potential_energy(), 0.0);
    }
  }
}

TEST(WallGrains, LatticeStartsClearOfTheLatticeGrains) {
  // A lattice start keeps every grain clear of every lattice grain: at least
  // (grow d + d_w) / 2 from its centre. Once the start only kept grow d from the wall surface,
  // which overlaps a lattice grain when grow d < d_w: large lattice grains, or a dense start.
  for (const double d_w : {1.12246204830937, 2.0}) {
    for (const double rho : {0.3, 0.6}) {  // 0.6: a dense start on the shrunken lattice
      Scene s = default_scene();
      s.drum.diameter = 14;
      s.drum.length = 12;
      s.drum.wall = WallKind::kGrains;
      s.drum.wall_grain_diameter = d_w;
      s.fill.n.reset();
      s.fill.rho = rho;
      const Simulation sim(s);
      const auto& p = sim.particles();
      const double grow = sim.save_state().grow;
      const auto lat = detail::WallLattice::make(7, 12, d_w, false);
      double worst = 0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        const double dij = 0.5 * (grow * p.diameter[i] + d_w);
        for (const auto& b : near_by_brute_force(lat, p.x[i], p.y[i], p.z[i], dij, 0.0))
          worst =
              std::max(worst, (dij - std::hypot(p.x[i] - b.x, p.y[i] - b.y, p.z[i] - b.z)) / dij);
      }
      EXPECT_EQ(worst, 0.0) << "d_w = " << d_w << ", rho = " << rho << ", grow " << grow;
    }
  }
}
