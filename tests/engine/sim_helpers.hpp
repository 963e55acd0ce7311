// Small scenes built in code for the engine's physics tests.
#pragma once

#include <vector>

#include "grancyl/scene.hpp"
#include "grancyl/simulation.hpp"

namespace grancyl::testing {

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

// Index of the particle with stable id `id` (the engine re-sorts particles).
inline std::size_t index_of(const Particles& p, std::uint32_t id) {
  for (std::size_t k = 0; k < p.size(); ++k)
    if (p.id[k] == id) return k;
  return p.size();
}

}  // namespace grancyl::testing
