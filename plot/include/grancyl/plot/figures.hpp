// The figures of Rapaport (2007) that grancyl-client draws: space-time plots of the big-particle
// fraction (Figs. 1, 3, 8), S_a and S_r against revolutions (Fig. 5) and the axially averaged
// surface profile (Fig. 15). Each render_* draws into a canvas; each write_* also writes a PNG
// and returns the axes, so that callers can find data positions in the picture.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "grancyl/plot/axes.hpp"
#include "grancyl/plot/canvas.hpp"

namespace grancyl::plot {

struct Figure {
  Canvas canvas;
  Axes axes;
};

struct SpacetimeOptions {
  int width = 1000, height = 420, font_scale = 2;
  std::string xlabel = "revolutions";
  std::string colour_label = "big fraction";
  double lo = 0.0, hi = 1.0;  // fractions drawn full blue / full red
  double centre = NAN;        // drawn white; NaN: the mean of the data (the mixed value)
  // false: column entry 0 at the bottom, y from 0 up to y_extent (axial position).
  // true: entry 0 at the top, y from 0 down to y_extent (depth below the free surface).
  bool origin_at_top = false;
};

// columns[i] is the profile at revolutions[i] (ascending); its entries divide [0, y_extent]
// into equal bins, -1 marks a bin without data. Each column is drawn across the time from
// midway to its previous sample to midway to its next one.
Figure render_spacetime(const std::vector<std::vector<double>>& columns,
                        const std::vector<double>& revolutions, double y_extent,
                        const std::string& title, const std::string& ylabel,
                        const SpacetimeOptions& options = {});
Axes write_spacetime_png(const std::filesystem::path& path,
                         const std::vector<std::vector<double>>& columns,
                         const std::vector<double>& revolutions, double y_extent,
                         const std::string& title, const std::string& ylabel,
                         const SpacetimeOptions& options = {});

struct SeriesOptions {
  int width = 900, height = 500, font_scale = 2, line_width = 2;
  std::string title, xlabel = "revolutions", ylabel;
  bool include_zero = true;  // keep y = 0 in view
};

// Colour of series i in series plots (blue, red, green, ...).
Rgb series_colour(std::size_t i);

// One line per series against the shared x; non-finite values break the line.
Figure render_series(const std::vector<double>& x, const std::vector<std::vector<double>>& series,
                     const std::vector<std::string>& labels, const SeriesOptions& options = {});
Axes write_series_png(const std::filesystem::path& path, const std::vector<double>& x,
                      const std::vector<std::vector<double>>& series,
                      const std::vector<std::string>& labels, const SeriesOptions& options = {});

struct SurfaceOptions {
  int width = 800, height = 560, font_scale = 2;
  std::string title = "surface profile", xlabel = "x", ylabel = "y";
  double big_radius = 5, small_radius = 3;  // point sizes, pixels
  bool equal_aspect = true;                 // same scale on x and y: true slope angle
};

inline constexpr Rgb kBigColour = colours::kRed;
inline constexpr Rgb kSmallColour = colours::kBlue;

// Surface height of big and small particles per x column (NaN: no particle there).
Figure render_surface_profile(const std::vector<double>& x, const std::vector<double>& small,
                              const std::vector<double>& big, const SurfaceOptions& options = {});
Axes write_surface_profile_png(const std::filesystem::path& path, const std::vector<double>& x,
                               const std::vector<double>& small, const std::vector<double>& big,
                               const SurfaceOptions& options = {});

}  // namespace grancyl::plot
