// Initial configurations: grains on a face-centred cubic lattice in the lower drum.
#pragma once

#include <vector>

#include "grancyl/scene.hpp"

namespace grancyl::detail {

struct LatticeState {
  std::vector<ParticleSpec> particles;
  // Diameter scale at t = 0 (< 1 when the fill is too dense for full-size grains on the
  // lattice; grains then grow to full size over the first growth_steps steps).
  double grow = 1.0;
};

// Lattice placement, species random by number fraction (mixed) or by axial block
// (presegregated). No two big grains are lattice neighbours, so no pair overlaps at t = 0.
LatticeState make_lattice_state(const Scene& scene);

}  // namespace grancyl::detail
