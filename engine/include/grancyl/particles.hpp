// Structure-of-arrays particle storage. Index order is the engine's (particles are
// re-sorted by cell at every neighbour rebuild); `id` is the stable identity.
#pragma once

#include <cstdint>
#include <vector>

#include "grancyl/scene.hpp"

namespace grancyl {

struct Particles {
  std::vector<double> x, y, z;        // position r_i
  std::vector<double> vx, vy, vz;     // velocity v_i
  std::vector<double> wx, wy, wz;     // angular velocity omega_i
  std::vector<double> fx, fy, fz;     // force of the current step
  std::vector<double> tx, ty, tz;     // torque of the current step
  std::vector<double> diameter;       // d_i (actual, drawn from the size distribution)
  std::vector<double> inv_mass;       // 1/m_i, m_i = d_i^3
  std::vector<double> inv_inertia;    // 1/I_i, I_i = m_i d_i^2 / 10 (solid sphere)
  std::vector<std::uint8_t> species;  // c_i
  std::vector<std::uint32_t> id;      // stable particle id, 0..N-1
  // Accumulated slip u of the contact with the curved wall (one wall contact per particle).
  std::vector<double> uwx, uwy, uwz;

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);
  // Append one particle; mass and inertia follow from the diameter (same density for all).
  void push_back(const ParticleSpec& p, std::uint32_t particle_id);
  // Apply a permutation: new index k takes old index perm[k]. `scratch` avoids allocation.
  // forces = false leaves f and tau unordered, for callers that recompute them next.
  void permute(const std::vector<std::uint32_t>& perm, std::vector<double>& scratch,
               std::vector<std::uint32_t>& scratch_u32, int threads = 1, bool forces = true);
};

inline double mass_of_diameter(double d) {
  return d * d * d;
}
inline double inertia_of(double mass, double d) {
  return 0.1 * mass * d * d;
}

}  // namespace grancyl
