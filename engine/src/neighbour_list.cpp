#include "neighbour_list.hpp"

#include "candidate_scan.hpp"

#include <algorithm>
#include <cmath>

#include <omp.h>
#include <stdexcept>
#include <string>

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
  grid.nx = grid.ny = std::max(1, static_cast<int>(std::ceil(2 * R / cell)));
  if (periodic) {
    // Whole cells must tile the period, and the stencil must not meet a pair from both sides.
    grid.nz = static_cast<int>(std::floor(drum_length / cell));
    if (grid.nz < 2 * kReach + 2)
      throw std::invalid_argument("drum.length: a periodic drum must be at least 3 neighbour "
                                  "cutoffs long (" + std::to_string(3 * cutoff_max) + ")");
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
  for (std::size_t i = 0; i < n; ++i) perm[counts_[cell_of_particle_[i]]++] = static_cast<std::uint32_t>(i);
}

namespace {

// The candidate scan of one owner, with everything it reads in locals (no aliasing with the
// output), writing partners to a raw buffer sized beforehand. Cells are sorted x fastest, so
// each stencil row of 2 kReach + 1 cells is one contiguous range of particles; the half
// stencil takes the owner's row from the owner on (partners j > i) plus the rows ahead.
struct CandidateSearch {
  const double *x, *y, *z, *d;
  const std::uint32_t *cell_start, *cell_of;
  int nx, ny, nz;
  double period, half_grow, skin;
  RowScanFn scan;  // vectorised candidate test, or nullptr for the loop below

  // f(first, last) for each particle range of i's half stencil.
  template <bool kP, class F>
  void for_each_cell(std::size_t i, F&& f) const {
    constexpr int r = NeighbourList::kReach;
    const std::uint32_t c = cell_of[i];
    const int cx = static_cast<int>(c % nx), cy = static_cast<int>((c / nx) % ny),
              cz = static_cast<int>(c / (static_cast<std::size_t>(nx) * ny));
    const int x_lo = std::max(0, cx - r), x_hi = std::min(nx - 1, cx + r);
    auto row = [&](int oy, int oz, int first_x) {
      const std::size_t base = (static_cast<std::size_t>(oz) * ny + oy) * nx;
      return std::pair{cell_start[base + first_x], cell_start[base + x_hi + 1]};
    };
    {
      const auto [a, b] = row(cy, cz, cx);
      (void)a;
      f(static_cast<std::uint32_t>(i + 1), b);  // own row: the owner's cell from i on, then +x
    }
    for (int dy = 1; dy <= r; ++dy) {
      if (cy + dy >= ny) break;
      const auto [a, b] = row(cy + dy, cz, x_lo);
      f(a, b);
    }
    for (int dz = 1; dz <= r; ++dz) {
      int oz = cz + dz;
      if (oz >= nz) {
        if (!kP) break;
        oz -= nz;
      }
      for (int dy = -r; dy <= r; ++dy) {
        const int oy = cy + dy;
        if (oy < 0 || oy >= ny) continue;
        const auto [a, b] = row(oy, oz, x_lo);
        f(a, b);
      }
    }
  }

  std::size_t candidates(std::size_t i) const {
    std::size_t total = 0;
    for_each_cell<true>(i, [&](std::uint32_t a, std::uint32_t b) { total += b > a ? b - a : 0; });
    return total;
  }

  template <bool kP>
  std::uint32_t collect(std::size_t i, std::uint32_t* __restrict out) const {
    const double xi = x[i], yi = y[i], zi = z[i], di = d[i];
    const double* __restrict px = x;
    const double* __restrict py = y;
    const double* __restrict pz = z;
    const double* __restrict pd = d;
    const double hg = half_grow, sk = skin, L = period, inv_l = 1.0 / period;
    std::uint32_t k = 0;
    if (scan) {
      const RowScan row{px, py, pz, pd, xi, yi, zi, di, hg, sk, L, inv_l};
      for_each_cell<kP>(i, [&](std::uint32_t a, std::uint32_t b) {
        if (a < b) k += scan(row, a, b, out + k);
      });
      return k;
    }
    for_each_cell<kP>(i, [&](std::uint32_t a, std::uint32_t b) {
      for (std::uint32_t j = a; j < b; ++j) {
        const double dx = xi - px[j], dy = yi - py[j];
        double dz = zi - pz[j];
        if constexpr (kP) dz -= L * std::nearbyint(dz * inv_l);
        const double rc = hg * (di + pd[j]) + sk;
        out[k] = j;  // written always, kept only if within the cutoff (no branch)
        k += (dx * dx + dy * dy + dz * dz < rc * rc) ? 1u : 0u;
      }
    });
    return k;
  }
};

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

  const CandidateSearch search{px, py, pz, pd, cell_start_.data(), cell_of_particle_.data(),
                               grid.nx, grid.ny, grid.nz, grid.length, 0.5 * grow, skin,
                               select_row_scan(grid.periodic_z)};
  // One pass: each thread collects the pairs of a contiguous block of owners, then the blocks
  // are concatenated in owner order, so the list does not depend on the thread count.
  start.resize(n + 1);
  if (static_cast<int>(thread_pairs_.size()) < threads) thread_pairs_.resize(threads);
  thread_offset_.assign(threads + 1, 0);
  const bool periodic = grid.periodic_z;
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const std::size_t i0 = n * t / nt, i1 = n * (t + 1) / nt;
    auto& buf = thread_pairs_[t];
    std::size_t used = 0;
    for (std::size_t i = i0; i < i1; ++i) {
      start[i] = static_cast<std::uint32_t>(used);
      const std::size_t bound = search.candidates(i);
      if (buf.size() < used + bound + 8) buf.resize(with_headroom(used + bound + 8));  // + 8: see RowScanFn
      used += periodic ? search.collect<true>(i, buf.data() + used)
                       : search.collect<false>(i, buf.data() + used);
    }
    thread_offset_[t + 1] = used;
#pragma omp barrier
#pragma omp single
    {
      for (int k = 0; k < nt; ++k) thread_offset_[k + 1] += thread_offset_[k];
      const std::size_t total = thread_offset_[nt];
      if (partner.capacity() < total) partner.reserve(with_headroom(total));
      partner.resize(total);
      start[n] = static_cast<std::uint32_t>(total);
    }
    const auto off = static_cast<std::uint32_t>(thread_offset_[t]);
    for (std::size_t i = i0; i < i1; ++i) start[i] += off;
    std::copy(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(used), partner.begin() + off);
  }
  const std::size_t npairs = partner.size();

  // Reverse index, filled in pair order (deterministic).
  rev_start.assign(n + 1, 0);
  for (std::size_t q = 0; q < npairs; ++q) ++rev_start[partner[q] + 1];
  for (std::size_t i = 0; i < n; ++i) rev_start[i + 1] += rev_start[i];
  if (rev_pair.capacity() < npairs) rev_pair.reserve(with_headroom(npairs));
  rev_pair.resize(npairs);
  counts_.assign(rev_start.begin(), rev_start.end() - 1);
  for (std::size_t q = 0; q < npairs; ++q) rev_pair[counts_[partner[q]]++] = static_cast<std::uint32_t>(q);
}

std::size_t NeighbourList::bytes() const {
  auto cap = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  std::size_t extra = 0;
  for (const auto& b : thread_pairs_) extra += cap(b);
  return extra + cap(start) + cap(partner) + cap(rev_start) + cap(rev_pair) + cap(cell_start_) +
         cap(counts_) + cap(cell_of_particle_);
}

}  // namespace grancyl::detail
