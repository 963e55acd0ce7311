// A snapshot Frame from the engine's particle state (the run driver's and the daemon's
// snapshots; handy for tools and tests). Part of grancyl_io, which links the engine; the
// formats themselves (grancyl/io/h5md.hpp) do not need it.
#pragma once

#include <cstdint>

#include "grancyl/particles.hpp"
#include "grancyl/records.hpp"

namespace grancyl::io {

// diameter_scale: the growth stage's scale (SimulationState::grow), so that a frame taken while
// the grains grow shows the diameters their contacts act at.
Frame make_frame(const Particles& p, std::int64_t step, double time, double revolutions,
                 double diameter_scale = 1.0);

}  // namespace grancyl::io
