// What a run records, as plain data: one Sample of the observables per sample interval (a row
// of the time series) and a Frame of the particle state at a sample time (a snapshot). The
// file formats (grancyl_formats) and the client use these without the engine.
#pragma once

#include <cstdint>
#include <vector>

namespace grancyl {

// One sample of the observables (one row of the time series, one column of the space-time plots).
struct Sample {
  std::int64_t step = 0;
  double time = 0, revolutions = 0;
  double s_a = 0, s_r = 0;    // Eqs. (6), (7)
  double kinetic_energy = 0;  // per particle
  int bands = 0;              // count_bands on the axial profile
  double particle_steps_per_second = 0;
  std::vector<double> axial_profile;   // big volume fraction per axial slice
  std::vector<double> radial_profile;  // big volume fraction by depth below the free surface
};

// A copy of the particle state taken at a sample time, for snapshot streams (cheap to share).
struct Frame {
  std::int64_t step = 0;
  double time = 0, revolutions = 0;
  std::vector<std::uint32_t> id;
  std::vector<float> x, y, z, vx, vy, vz;
  std::vector<float> diameter;
  std::vector<std::uint8_t> species;
};

}  // namespace grancyl
