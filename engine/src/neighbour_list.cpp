#include "neighbour_list.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "candidate_scan.hpp"

namespace grancyl::detail {

int CellGrid::cell_of(double x, double y, double z) const {
  int cx = static_cast<int>((x - x0) * inv_cell);
  int cy = static_cast<int>((y - y0) * inv_cell);
  const double zz = periodic_z ? z - length * std::floor(z / length) : z - z0;
  int cz = static_cast<int>(zz * inv_cell_z);
  cx = std::clamp(cx, 0, nx - 1);
  cy = std::clamp(cy, 0, ny - 1);
  cz = std::clamp(cz, 0, nz - 1);
  return (cz * ny + cy) * nx + cx;
}

void NeighbourList::configure(double drum_diameter, double drum_length, bool periodic,
                              double cutoff_max, double skin_in) {
  skin = skin_in;
  const double R = 0.5 * drum_diameter;
  // Cells of cutoff / kReach: the stencil reaches kReach cells each way, which scans about
  // half the volume of a 3 x 3 x 3 stencil of cutoff-sized cells.
  const double cell = cutoff_max / kReach;
  grid.periodic_z = periodic;
  grid.length = drum_length;
  grid.x0 = grid.y0 = -R;
  grid.z0 = 0;
  grid.inv_cell = 1.0 / cell;
  if (!grid_fits(drum_diameter, drum_length, periodic, cutoff_max))
    throw std::invalid_argument(
        "drum.diameter, drum.length: the cell list would need " +
        std::to_string(grid_cells(drum_diameter, drum_length, periodic, cutoff_max)) +
        " cells, more than 2^30");
  grid.nx = grid.ny = std::max(1, static_cast<int>(std::ceil(2 * R / cell)));
  if (periodic) {
    // Whole cells must tile the period, and the stencil must not meet a pair from both sides.
    if (!periodic_length_fits(drum_length, cutoff_max))
      throw std::invalid_argument(
          "drum.length: a periodic drum must be at least 3 neighbour "
          "cutoffs long (" +
          std::to_string(3 * cutoff_max) + ")");
    grid.nz = static_cast<int>(periodic_cells(drum_length, cutoff_max));
    grid.inv_cell_z = grid.nz / drum_length;
  } else {
    grid.nz = std::max(1, static_cast<int>(std::ceil(drum_length / cell)));
    grid.inv_cell_z = grid.inv_cell;
  }
}

bool NeighbourList::in_cell_order(const double* x, const double* y, const double* z,
                                  std::size_t n) const {
  int prev = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int c = grid.cell_of(x[i], y[i], z[i]);
    if (c < prev) return false;
    prev = c;
  }
  return true;
}

void NeighbourList::sort_order(const Particles& p, std::vector<std::uint32_t>& perm, int threads) {
  const std::size_t n = p.size();
  const std::size_t ncell = static_cast<std::size_t>(grid.nx) * grid.ny * grid.nz;
  cell_of_particle_.resize(n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i)
    cell_of_particle_[i] = static_cast<std::uint32_t>(grid.cell_of(p.x[i], p.y[i], p.z[i]));
  counts_.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++counts_[cell_of_particle_[i] + 1];
  for (std::size_t c = 0; c < ncell; ++c) counts_[c + 1] += counts_[c];
  perm.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    perm[counts_[cell_of_particle_[i]]++] = static_cast<std::uint32_t>(i);
}

namespace {

// The baseline candidate search of one owner, everything it reads in locals (no aliasing with
// the output). Branch-free: every candidate is written, and kept only if within the cutoff.
template <bool kP>
std::uint32_t collect(const CandidateScan& s, std::size_t i, std::uint32_t* __restrict out) {
  const double xi = s.x[i], yi = s.y[i], zi = s.z[i], di = s.d[i];
  const double* __restrict px = s.x;
  const double* __restrict py = s.y;
  const double* __restrict pz = s.z;
  const double* __restrict pd = s.d;
  const double hg = s.half_grow, sk = s.skin, L = s.period, inv_l = s.inv_period;
  std::uint32_t k = 0;
  s.stencil.for_each_row<kP>(i, [&](std::uint32_t a, std::uint32_t b) {
    for (std::uint32_t j = a; j < b; ++j) {
      const double dx = xi - px[j], dy = yi - py[j];
      double dz = zi - pz[j];
      if constexpr (kP) dz -= L * std::nearbyint(dz * inv_l);
      const double rc = hg * (di + pd[j]) + sk;
      out[k] = j;
      k += (dx * dx + dy * dy + dz * dz < rc * rc) ? 1u : 0u;
    }
  });
  return k;
}

}  // namespace

void NeighbourList::build(const double* px, const double* py, const double* pz, const double* pd,
                          std::size_t n, double grow, int threads) {
  const std::size_t ncell = static_cast<std::size_t>(grid.nx) * grid.ny * grid.nz;
  // Bin the (sorted) particles: cell_start_[c] .. cell_start_[c+1]. In cell order the first
  // particle of each cell is where the cell index steps up, which each thread can find alone.
  cell_start_.resize(ncell + 1);
  cell_of_particle_.resize(n);
#pragma omp parallel num_threads(threads)
  {
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i)
      cell_of_particle_[i] = static_cast<std::uint32_t>(grid.cell_of(px[i], py[i], pz[i]));
#pragma omp for schedule(static)
    for (std::size_t i = 0; i <= n; ++i) {
      const std::size_t lo = i == 0 ? 0 : cell_of_particle_[i - 1] + 1;
      const std::size_t hi = i == n ? ncell : cell_of_particle_[i];
      for (std::size_t c = lo; c <= hi; ++c) cell_start_[c] = static_cast<std::uint32_t>(i);
    }
  }

  const CandidateScan search{
      {cell_start_.data(), cell_of_particle_.data(), grid.nx, grid.ny, grid.nz},
      px,
      py,
      pz,
      pd,
      0.5 * grow,
      skin,
      grid.length,
      1.0 / grid.length};
  const bool periodic = grid.periodic_z;
  OwnerScanFn scan = select_owner_scan(periodic);
  if (!scan) scan = periodic ? collect<true> : collect<false>;
  // Every owner's half stencil lies in its own z plane of cells and the next kReach: the most
  // particles in kReach + 1 consecutive planes bounds anyone's candidates.
  const std::size_t plane = static_cast<std::size_t>(grid.nx) * grid.ny;
  std::size_t bound = 0;
  for (int cz = 0; cz < grid.nz; ++cz) {
    std::size_t count = 0;
    for (int k = 0; k <= kReach; ++k) {
      const std::size_t z = (cz + k) % grid.nz;
      count += cell_start_[(z + 1) * plane] - cell_start_[z * plane];
    }
    bound = std::max(bound, count);
  }
  // One pass: each thread collects the pairs of a contiguous block of owners, then the blocks
  // are concatenated in owner order, so the list does not depend on the thread count.
  start.resize(n + 1);
  rev_start.resize(n + 1);
  counts_.resize(n);
  if (static_cast<int>(thread_pairs_.size()) < threads) thread_pairs_.resize(threads);
  thread_offset_.assign(threads + 1, 0);
  rev_offset_.assign(threads + 1, 0);
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const std::size_t i0 = n * t / nt, i1 = n * (t + 1) / nt;
    auto& buf = thread_pairs_[t];
    std::size_t used = 0;
    for (std::size_t i = i0; i < i1; ++i) {
      start[i] = static_cast<std::uint32_t>(used);
      if (buf.size() < used + bound + 8)
        buf.resize(with_headroom(used + bound + 8));  // + 8: see OwnerScanFn
      used += scan(search, i, buf.data() + used);
    }
    thread_offset_[t + 1] = used;
#pragma omp barrier
#pragma omp single
    {
      for (int k = 0; k < nt; ++k) thread_offset_[k + 1] += thread_offset_[k];
      const std::size_t total = thread_offset_[nt];
      if (partner.capacity() < total) partner.reserve(with_headroom(total));
      partner.resize(total);
      if (rev_pair.capacity() < total) rev_pair.reserve(with_headroom(total));
      rev_pair.resize(total);
      start[n] = static_cast<std::uint32_t>(total);
      rev_start[0] = 0;
    }
    const auto off = static_cast<std::uint32_t>(thread_offset_[t]);
    for (std::size_t i = i0; i < i1; ++i) start[i] += off;
    std::copy(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(used), partner.begin() + off);
#pragma omp barrier
    // Reverse index of the partners j in [i0, i1), filled in pair order (deterministic, the
    // same for any thread count). A partner lies at most kReach cell planes ahead of its
    // owner, except across a periodic drum's seam (partners in the first planes, owners in
    // the last), so only the owners from kReach planes back (and then the last planes) are read.
    std::size_t lo = i1, tail = n;
    if (i0 < i1) {
      const std::size_t pz = cell_of_particle_[i0] / plane;
      lo = cell_start_[(pz > static_cast<std::size_t>(kReach) ? pz - kReach : 0) * plane];
      if (periodic && pz < static_cast<std::size_t>(kReach))
        tail = std::max<std::size_t>(i1, cell_start_[(grid.nz - kReach) * plane]);
    }
    const auto for_each_pair = [&](auto&& f) {
      for (std::uint32_t q = start[lo]; q < start[i1]; ++q) f(q);
      for (std::uint32_t q = start[tail]; q < start[n]; ++q) f(q);
    };
    for (std::size_t j = i0; j < i1; ++j) rev_start[j + 1] = 0;
    for_each_pair([&](std::uint32_t q) {
      const std::uint32_t j = partner[q];
      if (j >= i0 && j < i1) ++rev_start[j + 1];
    });
    std::size_t sum = 0;
    for (std::size_t j = i0; j < i1; ++j)
      rev_start[j + 1] = static_cast<std::uint32_t>(sum += rev_start[j + 1]);
    rev_offset_[t + 1] = sum;
#pragma omp barrier
#pragma omp single
    for (int k = 0; k < nt; ++k) rev_offset_[k + 1] += rev_offset_[k];
    const auto roff = static_cast<std::uint32_t>(rev_offset_[t]);
    for (std::size_t j = i0; j < i1; ++j) {
      rev_start[j + 1] += roff;
      counts_[j] = j == i0 ? roff : rev_start[j];
    }
    for_each_pair([&](std::uint32_t q) {
      const std::uint32_t j = partner[q];
      if (j >= i0 && j < i1) rev_pair[counts_[j]++] = q;
    });
  }
}

std::size_t NeighbourList::bytes() const {
  auto cap = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  std::size_t extra = 0;
  for (const auto& b : thread_pairs_) extra += cap(b);
  return extra + cap(start) + cap(partner) + cap(rev_start) + cap(rev_pair) + cap(cell_start_) +
         cap(counts_) + cap(cell_of_particle_);
}

}  // namespace grancyl::detail
