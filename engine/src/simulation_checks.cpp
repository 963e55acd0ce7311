// What stops a run with a clear message: a grain outside the drum, an overlap past kBlowUpOverlap.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "grancyl/scene_warnings.hpp"
#include "simulation_impl.hpp"

namespace grancyl {

void Simulation::Impl::check_contained() {
  const std::size_t n = p.size();
  // First offender by index (a min-reduction keeps the report independent of threads).
  std::size_t bad = n;
#pragma omp parallel for schedule(static) num_threads(threads) reduction(min : bad)
  for (std::size_t i = 0; i < n; ++i) {
    const double rho2 = p.x[i] * p.x[i] + p.y[i] * p.y[i];
    const bool bad_z = !features.periodic && !(p.z[i] >= 0.0 && p.z[i] <= L);
    if (!(rho2 <= R * R) || bad_z || !std::isfinite(p.z[i])) bad = std::min(bad, i);
  }
  if (bad == n) return;
  const std::size_t i = bad;
  std::ostringstream msg;
  msg << "particle " << p.id[i] << " left the drum at step " << step << " (r = (" << p.x[i] << ", "
      << p.y[i] << ", " << p.z[i] << ")); dt = " << dt
      << " is probably too large for k_n = " << scene.force.k_n;
  throw SimulationError(msg.str(), step, p.id[i], NAN);
}

double Simulation::Impl::grain_wall_overlap(std::size_t i) const {
  const double dij = 0.5 * (grow * p.diameter[i] + lattice.d_w);
  double worst = -1.0;
  lattice.for_each_near(
      p.x[i], p.y[i], p.z[i], dij, wall_angle, [&](double bx, double by, double bz, std::uint32_t) {
        const double dx = p.x[i] - bx, dy = p.y[i] - by, dz = p.z[i] - bz;
        worst = std::max(worst, (dij - std::sqrt(dx * dx + dy * dy + dz * dz)) / dij);
      });
  return worst;
}

void Simulation::Impl::report_blow_up() {
  // Find the deepest overlap (serially: this only runs once, on the way out).
  const std::size_t n = p.size();
  double worst = -1, overlap = 0;
  std::uint32_t who = 0, other = 0;
  std::string what = "particle";
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t q = nl.start[i]; q < nl.start[i + 1]; ++q) {
      const std::uint32_t j = nl.partner[q];
      double dz = p.z[i] - p.z[j];
      if (features.periodic) dz -= L * std::nearbyint(dz / L);
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
      const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double dij = 0.5 * grow * (p.diameter[i] + p.diameter[j]);
      if ((dij - dist) / dij > worst) {
        worst = (dij - dist) / dij;
        overlap = dij - dist;
        who = p.id[i];
        other = p.id[j];
        what = "particle";
      }
    }
    const double dd = grow * p.diameter[i];
    const double gap = R - std::sqrt(p.x[i] * p.x[i] + p.y[i] * p.y[i]);
    const double frac = grain_wall ? grain_wall_overlap(i) : (dd - gap) / dd;
    if (frac > worst) {
      worst = frac;
      overlap = grain_wall ? frac * 0.5 * (grow * p.diameter[i] + lattice.d_w) : dd - gap;
      who = p.id[i];
      what = "wall";
    }
  }
  std::ostringstream msg;
  msg << "blow-up at step " << step << ": particle " << who << " overlaps ";
  if (what == "wall")
    msg << (grain_wall ? "a grain of the curved wall" : "the curved wall");
  else
    msg << "particle " << other;
  msg << " by " << overlap << " (" << 100.0 * worst << "% of the contact diameter); "
      << blow_up_hint(scene);
  throw SimulationError(msg.str(), step, who, overlap);
}

}  // namespace grancyl
