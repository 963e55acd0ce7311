// The paper's segregation measures and profiles, computed from a particle configuration.
// Pure functions of (positions, species, diameters, drum geometry): the same code serves the
// running engine, `grancyl analyze` on snapshot files, and the client's plots.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace grancyl {

// A read-only view of one configuration; any container with contiguous storage will do.
struct ConfigView {
  std::span<const double> x, y, z;
  std::span<const double> diameter;
  std::span<const std::uint8_t> species;  // 0 small, 1 big
  double drum_diameter = 30.0;            // D
  double drum_length = 120.0;             // L
  double b = 1.8;                         // size ratio (weights b^3 in S_a)
};

// Axial slices used by S_a and the axial profile: n = max(1, round(L / width)) equal slices.
int axial_slice_count(double length, double width);

// Eq. (6), the slice-average reading (docs/observables.md):
// S_a = <|b^3 n_b(q) - n_s(q)|>_q / <b^3 n_b(q) + n_s(q)>_q; 0 even mix, 1 separated, and 0
// when one species is absent.
double axial_segregation(const ConfigView& c, double slice_width = 2.5);

// Eq. (7), the centre-of-mass reading: per species, mean-square distance in the x-y plane
// from that species' own centroid (by number); (big - small) / (all). Positive: small
// particles in the core. 0 when one species is absent.
double radial_segregation(const ConfigView& c);

// Volume fraction of big particles per axial slice (one column of the axial space-time plot).
// Slices without particles get -1.
std::vector<double> axial_profile(const ConfigView& c, double slice_width = 2.5);

// Free surface of the bed seen along the axis: y = intercept + slope * x, fitted over the inner
// 2/3 of the surface's x extent (column tops, column width `column`).
struct SurfaceFit {
  double slope = 0, intercept = 0;
  double x_min = 0, x_max = 0;  // extent of the surface
  bool valid = false;
};
SurfaceFit fit_free_surface(const ConfigView& c, double column = 1.0);

// Radial space-time column: big volume fraction in slices parallel to the fitted surface,
// by depth below it (bin width `depth_bin`, from the surface down), counting only particles in
// a slab normal to the surface whose width equals the bed depth. Grains up to one largest
// diameter above the line are the top bin's; higher ones (in flight) are left out. Empty bins
// get -1.
std::vector<double> radial_profile(const ConfigView& c, double depth_bin = 1.0);

// Axially averaged surface height per species: height of the topmost particle centre of that
// species in each x column and axial slice, where it is within one largest diameter of the
// cell's topmost grain of either species (else buried, not surface), averaged over those
// slices; a grain more than one largest diameter above all others in its cell (in flight)
// is dropped first. Columns where the species never reaches the surface get NaN. x of column k is
// -D/2 + (k + 0.5) * column.
struct SurfaceProfile {
  std::vector<double> x, small, big;
};
SurfaceProfile surface_profile(const ConfigView& c, double column = 1.0, double slice_width = 2.5);

// Number of axial bands in an axial profile (docs/observables.md): a slice is big-rich if its
// big fraction exceeds the profile mean by more than `threshold`, small-rich if it falls
// below by more than that, neutral otherwise (neutral slices join the nearest classified
// neighbour). Runs shorter than `min_slices` are absorbed into their neighbours; the count of
// the remaining runs, big-rich and small-rich alike, is the paper's band count (Table I, "Ax").
// 0 means no banding: no slice departs from the mean by more than the threshold, or all that
// do lean the same way (one run along the whole drum, such as small-rich slices at both end
// caps of an otherwise mixed drum).
// In an axially periodic drum the profile is a ring: the last slice neighbours the first, so
// a band that straddles z = 0 is one band, not two.
enum class AxialEnds { capped, periodic };
inline constexpr double kBandThreshold = 0.15;  // big-fraction departure from the mean
int count_bands(const std::vector<double>& axial_profile, int min_slices = 2,
                double threshold = kBandThreshold, AxialEnds ends = AxialEnds::capped);

}  // namespace grancyl
