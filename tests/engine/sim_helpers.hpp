// Small scenes built in code for the engine's physics tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "grancyl/scene.hpp"
#include "grancyl/simulation.hpp"

namespace grancyl::testing {

// D = 14, L = 12, N = 600 on one thread: a lattice fill too dense for full-size grains, so it
// starts them small and grows them (docs/model.md).
inline Scene growing_drum() {
  Scene s = default_scene();
  s.drum.diameter = 14;
  s.drum.length = 12;
  s.fill.n = 600;
  s.threads = 1;
  return s;
}

// A drum with explicit particles, gravity and rotation off unless set.
inline Scene particle_scene(std::vector<ParticleSpec> particles, double D = 30, double L = 30) {
  Scene s = default_scene();
  s.drum.diameter = D;
  s.drum.length = L;
  s.drum.omega = 0;
  s.gravity = 0;
  s.fill.n.reset();
  s.fill.initial = InitialState::kParticleList;
  s.fill.particles = std::move(particles);
  s.threads = 1;
  return s;
}

inline ParticleSpec grain(double x, double y, double z, double d = 1.0, Species c = kSmall) {
  ParticleSpec p;
  p.r = {x, y, z};
  p.diameter = d;
  p.species = c;
  return p;
}

// Bitwise equality of two runs' particle state (determinism and restart tests).
inline bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
inline bool same_state(const Simulation& a, const Simulation& b) {
  const auto& p = a.particles();
  const auto& q = b.particles();
  return p.id == q.id && same_bits(p.x, q.x) && same_bits(p.y, q.y) && same_bits(p.z, q.z) &&
         same_bits(p.vx, q.vx) && same_bits(p.vy, q.vy) && same_bits(p.vz, q.vz) &&
         same_bits(p.wx, q.wx) && same_bits(p.wy, q.wy) && same_bits(p.wz, q.wz) &&
         same_bits(p.uwx, q.uwx);
}

// Index of the particle with stable id `id` (the engine re-sorts particles).
inline std::size_t index_of(const Particles& p, std::uint32_t id) {
  for (std::size_t k = 0; k < p.size(); ++k)
    if (p.id[k] == id) return k;
  return p.size();
}

struct Collision {
  double restitution, duration;
};

// Two equal grains meet head on at relative speed 2; returns what the engine measured.
// `phase` in [0, 1) shifts the first touch by that fraction of a step.
inline Collision head_on(double dt, double d = 1.0, double phase = 0.0) {
  const double x0 = 0.55 * d + phase * dt;  // each grain moves at speed 1
  auto a = grain(-x0, 0, 15, d), b = grain(x0, 0, 15, d);
  a.v = {1, 0, 0};
  b.v = {-1, 0, 0};
  Scene s = particle_scene({a, b});
  s.dt = dt;
  Simulation sim(s);
  int contact_steps = 0;
  for (int k = 0; k < static_cast<int>(1.0 / dt); ++k) {
    sim.step();
    const auto& p = sim.particles();
    const double gap = std::abs(p.x[0] - p.x[1]);
    if (gap < d) ++contact_steps;
  }
  const auto& p = sim.particles();
  const std::size_t ia = index_of(p, 0), ib = index_of(p, 1);
  return {(p.vx[ib] - p.vx[ia]) / 2.0, contact_steps * dt};
}

// Many isolated elastic collisions (head-on and oblique, big and small, random impact phases
// relative to the step grid) plus elastic wall bounces: no dissipation anywhere, so the total
// energy must be conserved up to the integrator's error. Isolated pairs keep the comparison
// between step sizes free of chaos.
inline Scene elastic_gas(double dt) {
  std::vector<ParticleSpec> ps;
  std::uint64_t h = 12345;
  auto rnd = [&h] {
    h = h * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(h >> 11) * 0x1.0p-53;
  };
  for (int k = 0; k < 40; ++k) {
    const double z = 2 + 3.0 * k;
    const bool big = k % 3 == 0;
    const double d = (big ? 1.8 : 1.0) * (0.9 + 0.2 * rnd());
    const double y = -6 + 12 * rnd();
    auto a = grain(-1.0 - rnd(), y, z, d, big ? kBig : kSmall);
    auto b = grain(1.0 + rnd(), y + 0.6 * (rnd() - 0.5), z, 1.0);
    a.v = {1.0 + rnd(), 0, 0};
    b.v = {-1.0 - rnd(), 0, 0};
    ps.push_back(a);
    ps.push_back(b);
    auto c = grain(9 + 2 * rnd(), 0, z + 1.0, 1.0);  // one bounces off the curved wall
    c.v = {3.0, 0.2, 0};
    ps.push_back(c);
  }
  Scene s = particle_scene(ps, 30, 124);
  s.dt = dt;
  s.force.normal_damping = false;
  s.force.sliding_friction = false;
  s.force.tangential_spring = false;
  s.force.wall_friction = false;
  return s;
}

// Largest |E(t) - E(0)| / E(0) over t_end of the elastic gas.
inline double energy_error(double dt, double t_end) {
  Simulation sim(elastic_gas(dt));
  const double e0 = sim.kinetic_energy() + sim.potential_energy();
  double worst = 0;
  const int steps = static_cast<int>(std::lround(t_end / dt));
  for (int k = 0; k < steps; ++k) {
    sim.step();
    const double e = sim.kinetic_energy() + sim.potential_energy();
    worst = std::max(worst, std::abs(e - e0));
  }
  return worst / std::abs(e0);
}

}  // namespace grancyl::testing
