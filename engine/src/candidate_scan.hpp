// The candidate test of the neighbour-list build for one contiguous range of particles:
// which j in [a, b) lie within the pair cutoff of particle i. The baseline version is in
// neighbour_list.cpp; an AVX-512 version (candidate_scan_avx512.cpp) is chosen at run time
// with the pair kernel's instruction set, and gives the very same list (same arithmetic,
// same order).
#pragma once

#include <cstdint>

namespace grancyl::detail {

struct RowScan {
  const double *x, *y, *z, *d;   // cell-sorted positions and diameters
  double xi, yi, zi, di;         // the owner
  double half_grow, skin;        // cutoff: half_grow (d_i + d_j) + skin
  double period, inv_period;     // the axial period (periodic drums)
};

// Appends the j within the cutoff to out (in increasing j) and returns how many. May write up
// to 8 entries past the returned count.
using RowScanFn = std::uint32_t (*)(const RowScan&, std::uint32_t a, std::uint32_t b,
                                    std::uint32_t* out);

// The AVX-512 scan for this CPU and build, or nullptr where the baseline loop is used.
RowScanFn select_row_scan(bool periodic);
RowScanFn row_scan_avx512(bool periodic);

}  // namespace grancyl::detail
