#include "grancyl/fill.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "grancyl/particles.hpp"
#include "wall_lattice.hpp"

namespace grancyl {

double big_number_fraction(const FillParams& fill) {
  if (fill.big_fraction) return *fill.big_fraction;
  return 1.0 / (1.0 + fill.b * fill.b * fill.b);  // equal volumes of big and small
}

BlockLengths presegregated_block_lengths(const FillParams& fill, double length, int blocks) {
  const int n = std::max(1, blocks), small_blocks = (n + 1) / 2, big_blocks = n / 2;
  const double f = fill.big_fraction.value_or(0.0), b3 = fill.b * fill.b * fill.b;
  const double phi_big = fill.big_fraction ? f * b3 / (f * b3 + 1 - f) : 0.5;
  BlockLengths len{length * (1 - phi_big) / small_blocks,
                   big_blocks > 0 ? length * phi_big / big_blocks : 0.0};
  // Never shorter than the biggest grain (d_max = max(1, b) d_s): the scene's bound on blocks
  // (n d_max <= L) leaves the other kind of block the rest.
  const double d_max = kSmallDiameter * std::max(1.0, fill.b);
  if (big_blocks > 0 && len.big < d_max) {
    len.big = d_max;
    len.small = (length - big_blocks * d_max) / small_blocks;
  } else if (len.small < d_max && big_blocks > 0) {
    len.small = d_max;
    len.big = (length - small_blocks * d_max) / big_blocks;
  }
  return len;
}

double nominal_mean_volume(const FillParams& fill) {
  const double v_small = std::numbers::pi / 6.0 * std::pow(kSmallDiameter, 3);
  const double f = big_number_fraction(fill);
  return v_small * ((1.0 - f) + f * fill.b * fill.b * fill.b);
}

double effective_drum_volume(const DrumParams& drum) {
  const double d = drum.diameter - 1.0;
  const double l = drum.periodic ? drum.length : drum.length - 1.0;
  return std::numbers::pi / 4.0 * d * d * l;
}

std::int64_t resolved_particle_count(const Scene& scene) {
  const auto& f = scene.fill;
  if (f.initial == InitialState::kParticleList)
    return static_cast<std::int64_t>(f.particles.size());
  if (f.n) return *f.n;
  if (f.rho)
    return std::llround(*f.rho * effective_drum_volume(scene.drum) / nominal_mean_volume(f));
  return 0;
}

double fill_density(const Scene& scene, std::int64_t n) {
  return static_cast<double>(n) * nominal_mean_volume(scene.fill) /
         effective_drum_volume(scene.drum);
}

SpringDashpot spring_dashpot(double k_n, double gamma_n, double m_eff) {
  SpringDashpot s;
  s.omega0 = std::sqrt(k_n / m_eff);
  s.beta = gamma_n / (2.0 * m_eff);
  s.omega = std::sqrt(std::max(0.0, s.omega0 * s.omega0 - s.beta * s.beta));
  s.duration = s.omega > 0 ? std::numbers::pi / s.omega : INFINITY;
  s.restitution = std::exp(-s.beta * s.duration);
  return s;
}

double segment_depth(double bore, double area_fraction) {
  if (area_fraction <= 0) return 0;
  if (area_fraction >= 1) return bore;
  // A segment of central angle t covers (t - sin t) / 2 pi of the circle (increasing in t).
  double lo = 0, hi = 2 * std::numbers::pi;
  for (int it = 0; it < 100; ++it) {
    const double t = 0.5 * (lo + hi);
    ((t - std::sin(t)) / (2 * std::numbers::pi) < area_fraction ? lo : hi) = t;
  }
  return 0.5 * bore * (1 - std::cos(0.25 * (lo + hi)));
}

double smallest_diameter(const Scene& scene) {
  if (scene.fill.initial == InitialState::kParticleList) {
    double d = INFINITY;
    for (const ParticleSpec& p : scene.fill.particles)
      if (std::isfinite(p.diameter) && p.diameter > 0) d = std::min(d, p.diameter);
    if (std::isfinite(d)) return d;
  }
  // A generated fill: the smaller species it holds (b < 1 makes the "big" one smaller; a fill of
  // one species has only that one) at the bottom of its size range. The species are counted as
  // the lattice fill counts them (round(f N) big); from a file, by the fraction alone.
  const double f = big_number_fraction(scene.fill), b = scene.fill.b;
  const std::int64_t n = resolved_particle_count(scene);
  const bool big = n > 0 ? std::llround(f * static_cast<double>(n)) > 0 : f > 0;
  const bool small = n > 0 ? std::llround(f * static_cast<double>(n)) < n : f < 1;
  const double scale = !big ? 1.0 : !small ? b : std::min(1.0, b);
  return scale * (kSmallDiameter - kDiameterSpread);
}

DerivedQuantities derive(const Scene& scene, std::optional<double> particle_mm) {
  DerivedQuantities q;
  q.n = resolved_particle_count(scene);
  if (scene.fill.initial == InitialState::kParticleList) {
    // The list says which grains are big.
    q.n_big = std::count_if(scene.fill.particles.begin(), scene.fill.particles.end(),
                            [](const ParticleSpec& p) { return p.species == kBig; });
    q.big_fraction = q.n > 0 ? static_cast<double>(q.n_big) / static_cast<double>(q.n) : 0.0;
  } else {
    q.big_fraction = big_number_fraction(scene.fill);
    q.n_big = std::llround(q.big_fraction * static_cast<double>(q.n));
  }
  q.n_small = q.n - q.n_big;
  q.mass_small = std::pow(kSmallDiameter, 3);
  q.mass_big = std::pow(scene.fill.b * kSmallDiameter, 3);
  const double gamma_n = scene.force.normal_damping ? scene.force.gamma_n : 0.0;
  // The lightest pair (two of the smallest grains) has the shortest contact: that is the one
  // the time step must resolve.
  q.smallest_diameter = smallest_diameter(scene);
  const double m_min = mass_of_diameter(q.smallest_diameter);
  const auto sd = spring_dashpot(scene.force.k_n, gamma_n, 0.5 * m_min);
  q.collision_time = sd.duration;
  q.restitution = sd.restitution;
  q.dt_over_collision_time = scene.dt / q.collision_time;
  q.damping_dt = gamma_n * scene.dt / (0.5 * m_min);
  // A stuck contact's slip u oscillates under f_g = -k_g u. Each grain (I = m d^2 / 10, force
  // at d/2 from its centre) gives the slip an inverse mass 1/m + (d/2)^2 / I = 3.5/m: a pair
  // 7/m, a grain on the rigid wall 3.5/m. So omega_t = sqrt(7 k_t / m) with k_t the larger of
  // k_g and k_g_wall / 2.
  const auto& f = scene.force;
  if (f.tangential_spring) {
    const double k_t = std::max(f.k_g, f.wall_friction ? 0.5 * f.k_g_wall : 0.0);
    q.tangential_omega_dt = std::sqrt(7.0 * std::max(k_t, 0.0) / m_min) * scene.dt;
  }
  // Fr = Omega^2 D / 2g: 0 for a drum at rest, infinite without gravity.
  const double spin = scene.drum.omega * scene.drum.omega * scene.drum.diameter;
  q.froude = spin == 0           ? 0.0
             : scene.gravity > 0 ? spin / (2.0 * scene.gravity)
                                 : std::numeric_limits<double>::infinity();
  q.steps_per_revolution =
      scene.drum.omega != 0 ? 2.0 * std::numbers::pi / (std::abs(scene.drum.omega) * scene.dt) : 0;
  // The run steps until the phase reaches the plan: the first whole step at or past it (the
  // phase is summed step by step, so a plan of a whole number of steps may take one more).
  q.total_steps = std::ceil(q.steps_per_revolution * scene.revolutions);
  const double bore = scene.drum.diameter - 1.0;
  q.bed_depth = segment_depth(bore, fill_density(scene, q.n) / kBedPacking);
  q.base_compression = q.bed_depth * scene.gravity / scene.force.k_n;
  // The heavier and the smaller of the species the run holds (one alone: that one).
  const bool small_present = q.n_small > 0 || q.n_big == 0, big_present = q.n_big > 0;
  const double heavy = std::max(small_present ? q.mass_small : 0.0, big_present ? q.mass_big : 0.0);
  const double d_small = std::min(small_present ? kSmallDiameter : INFINITY,
                                  big_present ? scene.fill.b * kSmallDiameter : INFINITY);
  q.weight_compression = heavy * scene.gravity / scene.force.k_n / d_small;
  if (scene.drum.wall == WallKind::kGrains) {
    const auto w = detail::WallLattice::make(0.5 * scene.drum.diameter, scene.drum.length,
                                             scene.drum.wall_grain_diameter, scene.drum.periodic);
    q.wall_grains_around = w.n_phi;
    q.wall_rings = w.n_z;
  }
  if (particle_mm && scene.gravity > 0) {
    // g_MD L_MD / T_MD^2 = g with g = 10^4 mm/s^2, the paper's rounding of 9.81 m/s^2:
    // T_MD = 1e-2 sqrt(g_MD L_MD) s, the paper's 1e-2 sqrt(5 L_MD) at g_MD = 5.
    q.time_unit_s = 1e-2 * std::sqrt(scene.gravity * *particle_mm);
    q.rpm = scene.drum.omega / (2.0 * std::numbers::pi * *q.time_unit_s) * 60.0;
  }
  return q;
}

}  // namespace grancyl
