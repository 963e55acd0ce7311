// Starting a scene from a state produced elsewhere: a grancyl checkpoint or the last frame of
// an H5MD snapshot file (positions, velocities, diameters, species; spins where stored).
#pragma once

#include "grancyl/scene.hpp"

namespace grancyl {

// The scene with fill.initial = kParticleList and the file's particles (the run driver's start
// for fill.initial = "file", and what `grancyl validate` counts); throws io::FileFormatError
// (or std::invalid_argument naming fill.from_file) on a bad file.
Scene scene_with_particles_from_file(const Scene& scene);

}  // namespace grancyl
