// The simulation object: owns one drum's particles, neighbour lists and contact history.
// No global state; several Simulations may run side by side in one process.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "grancyl/particles.hpp"
#include "grancyl/scene.hpp"

namespace grancyl {

// Raised when the integration has become unphysical (overlap too deep, NaN, escape).
class SimulationError : public std::runtime_error {
 public:
  SimulationError(const std::string& what, std::int64_t step, std::uint32_t particle_id,
                  double overlap)
      : std::runtime_error(what), step_(step), particle_id_(particle_id), overlap_(overlap) {}
  std::int64_t step() const { return step_; }
  std::uint32_t particle_id() const { return particle_id_; }
  double overlap() const { return overlap_; }

 private:
  std::int64_t step_;
  std::uint32_t particle_id_;
  double overlap_;
};

// Accumulated slip u_ij of one pair contact, keyed by stable ids, oriented r_i - r_j with
// i = id_i. Independent of the neighbour list: what a checkpoint stores.
struct ContactRecord {
  std::uint32_t id_i = 0, id_j = 0;
  double ux = 0, uy = 0, uz = 0;
};

// Accumulated slip of one contact between grain `id` and the wall's lattice grain `site`
// (drum.wall = "grains" with a wall spring; site = ring * n_phi + azimuth index).
struct WallContactRecord {
  std::uint32_t id = 0, site = 0;
  double ux = 0, uy = 0, uz = 0;
};

// Everything needed to continue a run bit for bit (see docs/checkpoint.md).
struct SimulationState {
  Particles particles;                      // engine order, forces of the last step included
  std::vector<double> ref_x, ref_y, ref_z;  // positions at the last neighbour rebuild
  std::vector<ContactRecord> contacts;
  std::vector<WallContactRecord> wall_contacts;  // lattice-wall slips (empty otherwise)
  std::int64_t step = 0;
  double time = 0.0;
  double omega = 0.0;       // current wall angular velocity (steerable)
  double phase = 0.0;       // angle the wall has turned, integral of |Omega| dt
  double wall_angle = 0.0;  // the wall's azimuth, integral of Omega dt
  double grow = 1.0;        // diameter scale of the initial growth stage
};

struct NeighbourStats {
  double neighbours_per_particle = 0;  // half-list entries per particle
  double contacts_per_particle = 0;    // particle-particle contacts counted at both ends
  double wall_candidates = 0;          // fraction of particles checked against the wall
  std::int64_t rebuilds = 0;
  std::int64_t wall_slot_overflows = 0;  // lattice-wall contacts that found no slip slot (no f_g)
  std::int64_t wall_backstop_contacts = 0;  // full-size grain-steps at the lattice's backstop
  std::size_t bytes = 0;                    // memory held by particles, lists and history
};

class Simulation {
 public:
  // Builds the initial state the scene describes (lattice, particle list or file).
  explicit Simulation(const Scene& scene);
  // Continues from a saved state (checkpoint restart).
  Simulation(const Scene& scene, SimulationState state);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  void step();                   // one leapfrog step
  void run(std::int64_t steps);  // throws SimulationError on blow-up

  std::int64_t step_count() const;
  double time() const;
  double revolutions() const;  // n_R = integral of |Omega| dt / 2 pi (turns, either way)
  // The initial growth stage's diameter scale (1 once the grains are full size): contacts act
  // at this times particles().diameter.
  double diameter_scale() const;
  double omega() const;
  void set_omega(double omega);  // steer the drum speed between steps
  const Scene& scene() const;
  const Particles& particles() const;
  int threads() const;
  void set_threads(int threads);  // results do not depend on it (fixed summation order)

  SimulationState save_state() const;
  std::vector<ContactRecord> contact_history() const;
  NeighbourStats neighbour_stats() const;
  double kinetic_energy() const;    // translational + rotational
  double potential_energy() const;  // gravity + elastic normal springs

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace grancyl
