// Simulation's private state (Simulation::Impl) and the helpers its parts share. The methods
// live in files named for what they do: simulation_setup.cpp (coefficients, kernel choice),
// simulation_lists.cpp (neighbour and boundary lists, the slip history across a rebuild),
// simulation_step.cpp (leapfrog and pair forces), boundary_forces.cpp (curved wall, lattice
// wall, end caps), simulation_checks.cpp (containment and blow-up reports),
// simulation_measures.cpp (energies, list statistics) and simulation.cpp (the public API).
#pragma once

#include <cstdint>
#include <vector>

#include "contact_law.hpp"
#include "grancyl/simulation.hpp"
#include "lattice_slips.hpp"
#include "neighbour_list.hpp"
#include "pair_kernel.hpp"
#include "wall_lattice.hpp"

namespace grancyl {

namespace detail {

// Which optional parts the force kernel evaluates; fixed for a run.
struct KernelFeatures {
  bool friction;  // f_s (Eq. 3) at pairs or wall
  bool history;   // f_g: per-pair accumulated slip
  bool table;     // species-dependent gamma_s / mu
  bool periodic;  // minimum image along the axis, no end caps
};

}  // namespace detail

struct Simulation::Impl {
  Scene scene;
  Particles p;
  detail::NeighbourList nl;
  int threads = 1;

  // Per-pair storage, indexed like nl.partner.
  std::vector<double> hux, huy, huz;  // u_ij (oriented owner - partner)
  std::vector<double> pfx, pfy, pfz;  // force on the owner
  std::vector<double> pwx, pwy, pwz;  // r_ij x f_t / (d_i + d_j); torques -d_i w, -d_j w
  // Previous list, kept to carry the history across a rebuild.
  std::vector<std::uint32_t> old_start, old_partner;
  std::vector<double> old_hux, old_huy, old_huz;

  std::vector<double> ref_x, ref_y, ref_z;                        // positions at the last rebuild
  std::vector<std::uint32_t> wall_list, cap_list;                 // boundary candidates
  std::vector<std::vector<std::uint32_t>> wall_parts, cap_parts;  // per thread, while listing
  std::vector<std::uint32_t> perm, inv_perm, scratch_u32;
  std::vector<double> top_disp;  // per thread: the two largest squared displacements
  std::vector<double> scratch;

  std::int64_t step = 0;
  double time = 0, omega = 0, phase = 0;
  double wall_angle = 0;  // the wall's azimuth, integral of Omega dt (where its grains are)
  double grow = 1.0;      // diameter scale of the initial growth stage
  std::int64_t rebuilds = 0;
  bool need_rebuild = true;

  detail::KernelFeatures features{};
  bool wall_history = false;         // the wall's spring (k_g_wall), independent of the pairs' k_g
  detail::PairKernel pair_kernel;    // instantiation for this scene's features
  std::vector<double> rec_store;     // packed per-grain records, when pair_kernel.packed
  double* rec = nullptr;             // rec_store's first 64-byte boundary
  bool records_current = false;      // rec holds this step's x, v, w (packed by kick_drift)
  bool pack_while_kicking = false;   // pack in kick_drift rather than in a pass of its own
  std::vector<std::uint32_t> owner;  // owner i of each pair (flat pair loop)
  std::vector<std::int32_t> species32;  // c_i widened, refreshed at every rebuild
  detail::ContactCoefficients pair_coef[2][2];
  detail::ContactCoefficients wall_coef[2];
  double cap_k_n = 0, cap_gamma_n = 0;
  double R = 0, L = 0, dt = 0, g = 0;
  bool grain_wall = false;       // drum.wall = "grains"
  detail::WallLattice lattice;   // its grains, when grain_wall
  bool lattice_history = false;  // grain_wall with the wall's spring: slips per contact
  detail::LatticeSlips lattice_slips;
  std::int64_t lattice_overflows = 0;  // contacts beyond the slots (no f_g there)
  std::int64_t lattice_backstops = 0;  // full-size grains that reached the lattice's backstop

  // Largest centre distance at which grain i (diameter d) can touch the curved wall.
  double wall_reach(double d) const { return grain_wall ? 0.5 * (d + lattice.d_w) : d; }

  void configure(const Scene& s);
  void set_particles(std::vector<ParticleSpec> specs);
  void choose_packing();
  void rebuild(bool keep_forces = false);  // keep_forces: f, tau stay valid (a restart)
  void build_lists_from(const std::vector<double>& rx, const std::vector<double>& ry,
                        const std::vector<double>& rz);
  void transfer_history();
  void resize_pair_buffers();
  void kick_drift();
  void kick();
  void compute_forces();
  void pair_forces();
  void reserve_records();
  void pack_records();
  // Grain i's kernel inputs: x y z d | vx vy vz c | wx wy wz 0 (pair_kernel.hpp).
  void pack_record(std::size_t i) {
    double* __restrict g = rec + detail::kRecordDoubles * i;
    g[0] = p.x[i];
    g[1] = p.y[i];
    g[2] = p.z[i];
    g[3] = p.diameter[i];
    g[4] = p.vx[i];
    g[5] = p.vy[i];
    g[6] = p.vz[i];
    g[7] = static_cast<double>(species32[i]);
    g[8] = p.wx[i];
    g[9] = p.wy[i];
    g[10] = p.wz[i];
    g[11] = 0.0;
  }
  template <bool kF, bool kH>
  void wall_forces();
  template <bool kF, bool kH>
  void grain_wall_forces();
  double grain_wall_overlap(std::size_t i) const;  // deepest overlap / contact distance
  void cap_forces();
  void boundary_forces();  // curved wall (image or lattice) and caps, by the scene
  void gather_partner_forces();
  [[noreturn]] void report_blow_up();
  void check_contained();
  void do_step();
};

}  // namespace grancyl
