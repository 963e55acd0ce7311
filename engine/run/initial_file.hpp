// Starting a scene from a state produced elsewhere: a grancyl checkpoint or the last frame of
// an H5MD snapshot file (positions, velocities, diameters, species; spins where stored).
#pragma once

#include "grancyl/scene.hpp"

namespace grancyl::detail {

// The scene with fill.initial = kParticleList and the file's particles; throws
// io::FileFormatError (or std::invalid_argument naming fill.from_file) on a bad file.
Scene scene_with_particles_from_file(const Scene& scene);

}  // namespace grancyl::detail
