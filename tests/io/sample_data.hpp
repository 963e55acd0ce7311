// Synthetic frames and samples of known content, shared by the tests and make_samples.
// Particle with id r has, in frame f: position (0.01 r + f, -0.02 r, 0.1 r + 0.5 f),
// velocity (r, f, -1), diameter 1 + 0.001 r, species r % 2; step 100 (f + 1), time
// 0.5 (f + 1), revolutions 0.25 (f + 1). Rows come in an order unlike id order, per frame.
#pragma once

#include <cstdint>

#include "grancyl/run/run_driver.hpp"
#include "grancyl/scene.hpp"

namespace grancyl::iotest {

inline Frame synthetic_frame(int n, int f, std::int64_t step = -1) {
  Frame fr;
  fr.step = step >= 0 ? step : 100 * (f + 1);
  fr.time = 0.5 * (f + 1);
  fr.revolutions = 0.25 * (f + 1);
  for (int k = 0; k < n; ++k) {
    // A permutation of 0..n-1 for n coprime to 7 (the tests use such n).
    const int r = (k * 7 + f * 3) % n;
    fr.id.push_back(static_cast<std::uint32_t>(r));
    fr.x.push_back(static_cast<float>(0.01 * r + f));
    fr.y.push_back(static_cast<float>(-0.02 * r));
    fr.z.push_back(static_cast<float>(0.1 * r + 0.5 * f));
    fr.vx.push_back(static_cast<float>(r));
    fr.vy.push_back(static_cast<float>(f));
    fr.vz.push_back(-1.0f);
    fr.diameter.push_back(static_cast<float>(1 + 0.001 * r));
    fr.species.push_back(static_cast<std::uint8_t>(r % 2));
  }
  return fr;
}

inline Sample synthetic_sample(int k, int axial = 5, int radial = -1) {
  Sample s;
  s.step = 1000 * (k + 1);
  s.time = 5.0 * (k + 1);
  s.revolutions = 0.5 * (k + 1);
  s.s_a = 0.1 * k;
  s.s_r = -0.05 * k;
  s.kinetic_energy = 1.5 + k;
  s.bands = k + 1;
  s.particle_steps_per_second = 1e6;
  for (int i = 0; i < axial; ++i) s.axial_profile.push_back(0.2 * k + 0.01 * i);
  for (int i = 0; i < (radial >= 0 ? radial : 1 + k); ++i) s.radial_profile.push_back(0.3 + i);
  return s;
}

inline Scene sample_scene(bool periodic = false) {
  Scene s = default_scene();
  s.drum.diameter = 14;
  s.drum.length = 12;
  s.drum.periodic = periodic;
  s.fill.b = 2.0;
  return s;
}

}  // namespace grancyl::iotest
