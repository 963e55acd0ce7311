// The data behind `grancyl-client plot`, whatever its source (a server or a time-series
// file), and the pictures drawn from it.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "grancyl/observables.hpp"

namespace grancyl::client {

struct PlotData {
  std::string title;                          // run id or file name
  std::vector<double> revolutions, s_a, s_r;  // one entry per sample
  std::vector<std::vector<double>> axial;     // axial profile per sample (-1: empty slice)
  std::vector<std::vector<double>> radial;    // radial profile per sample, surface first
  double drum_length = 120.0;                 // extent of the axial profile
  double radial_bin = 1.0;                    // depth per radial bin
  std::optional<SurfaceProfile> surface;      // averaged over the frames available
  int surface_frames = 0;

  void add_sample(double revolutions, double s_a, double s_r, std::vector<double> axial,
                  std::vector<double> radial);
};

// Point-wise mean of several profiles over the frames that have a value (NaN where none do).
// The profiles must share their x columns (same drum and column width).
SurfaceProfile average_profiles(const std::vector<SurfaceProfile>& profiles);

// Columns padded with -1 to the longest one (radial profiles vary with the bed depth).
std::vector<std::vector<double>> padded(const std::vector<std::vector<double>>& columns);
// How many of the radial profile's bins the radial space-time plot shows: down to the deepest
// that holds grains (>= 0) in at least a tenth of the columns.
std::size_t radial_bins_in_use(const std::vector<std::vector<double>>& columns);

// Writes axial_spacetime.png, radial_spacetime.png, segregation.png and (with a surface)
// surface_profile.png into `dir`; returns the files written. Pictures without data are
// skipped.
std::vector<std::filesystem::path> write_plots(const PlotData& data,
                                               const std::filesystem::path& dir);

}  // namespace grancyl::client
