// The candidate search of the neighbour-list build for one owner i: which j in i's half
// stencil lie within the pair cutoff. The baseline loop is in neighbour_list.cpp; an AVX-512
// version (candidate_scan_avx512.cpp) is chosen at run time with the pair kernel's
// instruction set and gives the very same list (same arithmetic, same order).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace grancyl::detail {

// Cells are sorted x fastest, so each stencil row of 2 kReach + 1 cells is one contiguous
// range of particles; the half stencil takes the owner's row from the owner on (partners
// j > i) plus the rows ahead.
struct Stencil {
  static constexpr int kReach = 2;  // half-width in cells (cell edge = cutoff / kReach)
  const std::uint32_t *cell_start, *cell_of;
  int nx, ny, nz;

  // f(first, last) for each particle range of i's half stencil, in increasing order except
  // where a periodic drum wraps around.
  template <bool kP, class F>
  void for_each_row(std::size_t i, F&& f) const {
    constexpr int r = kReach;
    const std::uint32_t c = cell_of[i];
    const int cx = static_cast<int>(c % nx), cy = static_cast<int>((c / nx) % ny),
              cz = static_cast<int>(c / (static_cast<std::size_t>(nx) * ny));
    const int x_lo = std::max(0, cx - r), x_hi = std::min(nx - 1, cx + r);
    const auto row_end = [&](int oy, int oz) {
      return cell_start[(static_cast<std::size_t>(oz) * ny + oy) * nx + x_hi + 1];
    };
    const auto row_begin = [&](int oy, int oz) {
      return cell_start[(static_cast<std::size_t>(oz) * ny + oy) * nx + x_lo];
    };
    f(static_cast<std::uint32_t>(i + 1), row_end(cy, cz));  // own row: the owner's cell from i on
    for (int dy = 1; dy <= r; ++dy) {
      if (cy + dy >= ny) break;
      f(row_begin(cy + dy, cz), row_end(cy + dy, cz));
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
        f(row_begin(oy, oz), row_end(oy, oz));
      }
    }
  }
};

struct CandidateScan {
  Stencil stencil;
  const double *x, *y, *z, *d;  // cell-sorted positions and diameters
  double half_grow, skin;       // cutoff: half_grow (d_i + d_j) + skin
  double period, inv_period;    // the axial period (periodic drums)
};

// Writes i's partners to out (in stencil order) and returns how many. May write up to 8
// entries past the returned count.
using OwnerScanFn = std::uint32_t (*)(const CandidateScan&, std::size_t i, std::uint32_t* out);

// The AVX-512 search for this CPU and build, or nullptr where the baseline loop is used.
OwnerScanFn select_owner_scan(bool periodic);
OwnerScanFn owner_scan_avx512(bool periodic);

}  // namespace grancyl::detail
