// How a scene's fill settings become particle counts, and the derived quantities a
// researcher checks before a run (collision time, Froude number, physical units).
#pragma once

#include <cstdint>
#include <optional>

#include "grancyl/scene.hpp"

namespace grancyl {

// Number fraction of big particles: the configured value, else equal volumes 1/(1+b^3).
double big_number_fraction(const FillParams& fill);

// A presegregated start's alternating blocks (small first, fill.blocks of them along L), each
// as long as its share of its species' volume so the bed starts level: ceil(n/2) small blocks
// share L (1 - phi_b), floor(n/2) big ones L phi_b, phi_b the big grains' volume fraction
// (1/2 at equal volumes; f b^3 / (f b^3 + 1 - f) at a number fraction f: the mean grain
// volume scales as b^3); none shorter than b d_s, though, where so few grains of one kind
// would make their blocks thinner than a grain (the bed is then deeper there).
struct BlockLengths {
  double small = 0, big = 0;  // each block's length
};
BlockLengths presegregated_block_lengths(const FillParams& fill, double length, int blocks);

// Mean nominal particle volume (pi/6)(d_s^3) weighted by species, big sizes scaled by b:
// the volume the rho <-> N mapping uses (docs/model.md).
double nominal_mean_volume(const FillParams& fill);

// Effective drum volume pi (D-1)^2 (L-1) / 4 (soft walls shrink D and L by about one unit).
double effective_drum_volume(const DrumParams& drum);

// N from fill.n, or from rho: N = round(rho * V_eff / v_nominal). Explicit particle lists
// give their own size.
std::int64_t resolved_particle_count(const Scene& scene);
// rho implied by N (the inverse of the mapping above).
double fill_density(const Scene& scene, std::int64_t n);

struct DerivedQuantities {
  std::int64_t n = 0, n_big = 0, n_small = 0;
  double big_fraction = 0;
  double mass_small = 0, mass_big = 0;  // nominal (d = d_s and b d_s)
  double smallest_diameter = 0;         // of the lightest grain the run will hold
  double collision_time = 0;            // linear spring-dashpot, lightest (smallest) pair
  double restitution = 0;               // normal coefficient of restitution of that pair
  double dt_over_collision_time = 0;
  // omega_t dt of a stuck contact's slip oscillation under k_g (or k_g_wall) between the
  // lightest grains; 0 without the tangential spring. Leapfrog is unstable above 2.
  double tangential_omega_dt = 0;
  // gamma_n dt / m_eff of that lightest pair (m_eff = m / 2): the damping's own step. Leapfrog's
  // explicit damping is unstable above 2, whatever k_n (past critical damping, 2 sqrt(k_n
  // m_eff), the collision-time check no longer sees it); 0 without normal damping.
  double damping_dt = 0;
  double froude = 0;  // Fr = Omega^2 D / 2g
  double steps_per_revolution = 0;
  double total_steps = 0;  // ceil(steps per revolution x revolutions); the run may take one more
  std::int64_t wall_grains_around = 0,
               wall_rings = 0;  // lattice wall (drum.wall = "grains"): n_phi, n_z
  // Static compression by gravity, as fractions of a diameter (the blow-up bound is 0.5). The
  // paper's estimate: "at the base of a static column of 10 small particles the overlap will
  // be 5%", i.e. h g / k_n for a column of h grains of diameter and mass about 1.
  double bed_depth = 0;           // h: depth of the bed, a circular segment of the bore (D - 1)
                                  // holding the grains at packing fraction kBedPacking
  double base_compression = 0;    // h g / k_n
  double weight_compression = 0;  // m g / k_n of the heavier nominal grain on a single contact,
                                  // over the smaller nominal diameter
  // Physical units when a particle size in mm is given (paper, Parameters section).
  std::optional<double> time_unit_s;  // T_MD = 1e-2 sqrt(g L_MD) s (1e-2 sqrt(5 L_MD) at g = 5);
                                      // unset without gravity
  std::optional<double> rpm;          // Omega / (2 pi T_MD) * 60
};
DerivedQuantities derive(const Scene& scene, std::optional<double> particle_mm = {});

// Diameter of the smallest grain the scene will hold: a particle list's own smallest, else
// min(1, b) (d_s - 0.2), the bottom of the smaller species' size range.
double smallest_diameter(const Scene& scene);

// Solid fraction of a resting bed of these grains (random packing of near-monodisperse
// spheres), for the bed depth above.
inline constexpr double kBedPacking = 0.6;
// Depth of a circular segment covering `area_fraction` of a circle of diameter `bore`.
double segment_depth(double bore, double area_fraction);

// Closed forms for a head-on linear spring-dashpot collision of reduced mass m_eff.
struct SpringDashpot {
  double omega0 = 0, beta = 0, omega = 0;  // sqrt(k/m), gamma/(2m), damped frequency
  double duration = 0;                     // pi / omega
  double restitution = 0;                  // exp(-beta * duration)
};
SpringDashpot spring_dashpot(double k_n, double gamma_n, double m_eff);

}  // namespace grancyl
