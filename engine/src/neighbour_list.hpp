// Cell list plus Verlet half list with a skin. At every rebuild the particles are re-sorted by
// cell (the single largest speed factor for this scene: neighbours become near in memory).
// Each pair is stored once, under its "owner" i; a reverse index lets every particle gather
// the pairs it is partner in, so force sums have a fixed order whatever the thread schedule.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "candidate_scan.hpp"
#include "grancyl/particles.hpp"

namespace grancyl::detail {

// Capacity for a per-pair buffer of n entries: the pair count drifts by a few per cent
// between rebuilds, so a little headroom avoids reallocating in the step loop without
// spending much of the 1 KiB-per-particle budget.
inline std::size_t with_headroom(std::size_t n) {
  return n + n / 32 + 64;
}

struct CellGrid {
  double x0 = 0, y0 = 0, z0 = 0;  // lower corner
  double inv_cell = 1;            // 1 / cell edge in x and y
  double inv_cell_z = 1;          // 1 / cell edge along the axis
  int nx = 1, ny = 1, nz = 1;
  bool periodic_z = false;
  double length = 0;  // L, the period when periodic_z

  int cell_of(double x, double y, double z) const;
};

// Whether an axially periodic drum of length L tiles into enough cells of cutoff / kReach that
// the stencil never meets one pair from both sides: at least 2 kReach + 2 cells, i.e. about 3
// cutoffs. Scene validation asks the same question, so what it accepts the list can build.
inline double periodic_cells(double drum_length, double cutoff_max) {
  return std::floor(drum_length / (cutoff_max / Stencil::kReach));  // a double: L may be huge
}
inline bool periodic_length_fits(double drum_length, double cutoff_max) {
  return periodic_cells(drum_length, cutoff_max) >= 2 * Stencil::kReach + 2;  // false for NaN
}

// Cells the grid of a drum D x L will hold, as a double since the drum may be huge. Cell
// indices are int and per-cell offsets uint32, and the offsets cost 8 bytes a cell, so the
// grid is capped at kMaxGridCells; scene validation asks the same question.
inline constexpr double kMaxGridCells = 1 << 30;
inline double grid_cells(double drum_diameter, double drum_length, bool periodic,
                         double cutoff_max) {
  const double cell = cutoff_max / Stencil::kReach;
  const double across = std::max(1.0, std::ceil(drum_diameter / cell));
  const double along = periodic ? periodic_cells(drum_length, cutoff_max)
                                : std::max(1.0, std::ceil(drum_length / cell));
  return across * across * along;
}
inline bool grid_fits(double drum_diameter, double drum_length, bool periodic, double cutoff_max) {
  return grid_cells(drum_diameter, drum_length, periodic, cutoff_max) <= kMaxGridCells;
}

class NeighbourList {
 public:
  static constexpr int kReach = Stencil::kReach;  // stencil half-width in cells

  // cutoff_max: the largest d_ij + skin of any pair (sets the cell edge).
  void configure(double drum_diameter, double drum_length, bool periodic, double cutoff_max,
                 double skin);

  // Counting sort by cell: perm[new] = old. Stable, so an already sorted set maps to itself.
  void sort_order(const Particles& p, std::vector<std::uint32_t>& perm, int threads);

  // True if the particles are in cell order for this grid (a list can be built without a
  // sort; checkpoints keep that order so a restart rebuilds the very same list).
  bool in_cell_order(const double* x, const double* y, const double* z, std::size_t n) const;

  // Builds the half list for the given (cell-sorted) positions, pair cutoff
  // grow * (d_i + d_j) / 2 + skin.
  void build(const double* x, const double* y, const double* z, const double* d, std::size_t n,
             double grow, int threads);

  std::size_t pairs() const { return partner.size(); }
  std::size_t bytes() const;

  std::vector<std::uint32_t> start;      // owner i's pairs: [start[i], start[i+1])
  std::vector<std::uint32_t> partner;    // j of each pair
  std::vector<std::uint32_t> rev_start;  // pairs in which j is partner: [rev_start[j], ...)
  std::vector<std::uint32_t> rev_pair;   // pair index

  CellGrid grid;
  double skin = 0.4;

 private:
  std::vector<std::uint32_t> cell_start_, counts_;
  std::vector<std::uint32_t> cell_of_particle_;
  std::vector<std::vector<std::uint32_t>> thread_pairs_;  // per-thread build buffers
  std::vector<std::size_t> thread_offset_, rev_offset_;
};

}  // namespace grancyl::detail
