#include "plot_data.hpp"

#include <algorithm>
#include <cmath>

#include "grancyl/plot/figures.hpp"

namespace grancyl::client {

namespace fs = std::filesystem;

void PlotData::add_sample(double rev, double sa, double sr, std::vector<double> ax,
                          std::vector<double> rad) {
  revolutions.push_back(rev);
  s_a.push_back(sa);
  s_r.push_back(sr);
  axial.push_back(std::move(ax));
  radial.push_back(std::move(rad));
}

SurfaceProfile average_profiles(const std::vector<SurfaceProfile>& profiles) {
  if (profiles.empty()) return {};
  SurfaceProfile mean;
  mean.x = profiles.front().x;
  const std::size_t n = mean.x.size();
  mean.small.assign(n, NAN);
  mean.big.assign(n, NAN);
  for (auto [out, member] : {std::pair{&mean.small, &SurfaceProfile::small},
                             std::pair{&mean.big, &SurfaceProfile::big}}) {
    for (std::size_t k = 0; k < n; ++k) {
      double sum = 0;
      int m = 0;
      for (const auto& p : profiles) {
        const auto& v = p.*member;
        if (k < v.size() && std::isfinite(v[k])) sum += v[k], ++m;
      }
      if (m > 0) (*out)[k] = sum / m;
    }
  }
  return mean;
}

std::vector<std::vector<double>> padded(const std::vector<std::vector<double>>& columns) {
  std::size_t longest = 0;
  for (const auto& c : columns) longest = std::max(longest, c.size());
  std::vector<std::vector<double>> out = columns;
  for (auto& c : out) c.resize(longest, -1.0);
  return out;
}

// Its bins run to D, while a bed is about D/3 deep (a loose start's first samples reach
// further), which left most of the picture grey.
std::size_t radial_bins_in_use(const std::vector<std::vector<double>>& columns) {
  std::size_t longest = 0;
  for (const auto& c : columns) longest = std::max(longest, c.size());
  std::vector<std::size_t> filled(longest, 0);
  for (const auto& c : columns)
    for (std::size_t k = 0; k < c.size(); ++k) filled[k] += c[k] >= 0;
  std::size_t keep = longest;
  while (keep > 1 && 10 * filled[keep - 1] < columns.size()) --keep;
  return keep;
}

// What the space-time plots' colours mean, under their time axis.
constexpr const char* kSpacetimeKey =
    "revolutions   (white: the run's mean big fraction; grey: no grains)";

std::vector<fs::path> write_plots(const PlotData& d, const fs::path& dir) {
  fs::create_directories(dir);
  std::vector<fs::path> written;
  const bool any_axial =
      std::any_of(d.axial.begin(), d.axial.end(), [](const auto& c) { return !c.empty(); });
  const bool any_radial =
      std::any_of(d.radial.begin(), d.radial.end(), [](const auto& c) { return !c.empty(); });
  if (!d.revolutions.empty() && any_axial) {
    const auto file = dir / "axial_spacetime.png";
    plot::SpacetimeOptions o;
    o.xlabel = kSpacetimeKey;
    o.colour_label = "big volume fraction";
    plot::write_spacetime_png(file, padded(d.axial), d.revolutions, d.drum_length,
                              d.title + ": axial space-time", "axial position z (length)", o);
    written.push_back(file);
  }
  if (!d.revolutions.empty() && any_radial) {
    auto cols = padded(d.radial);
    const std::size_t bins = radial_bins_in_use(cols);
    for (auto& c : cols) c.resize(bins);
    const auto file = dir / "radial_spacetime.png";
    plot::SpacetimeOptions o;
    o.origin_at_top = true;
    o.xlabel = kSpacetimeKey;
    o.colour_label = "big volume fraction";
    plot::write_spacetime_png(file, cols, d.revolutions, static_cast<double>(bins) * d.radial_bin,
                              d.title + ": radial space-time", "depth below surface (length)", o);
    written.push_back(file);
  }
  if (!d.revolutions.empty()) {
    const auto file = dir / "segregation.png";
    plot::SeriesOptions o;
    o.title = d.title + ": segregation";
    o.ylabel = "segregation";
    plot::write_series_png(file, d.revolutions, {d.s_a, d.s_r}, {"S_a", "S_r"}, o);
    written.push_back(file);
  }
  if (d.surface && !d.surface->x.empty()) {
    const auto file = dir / "surface_profile.png";
    plot::SurfaceOptions o;
    o.title = d.title + ": surface profile";
    o.xlabel = "x across the drum (length)";
    o.ylabel = "height y (length)";
    if (d.surface_frames > 1) o.title += " (" + std::to_string(d.surface_frames) + " frames)";
    plot::write_surface_profile_png(file, d.surface->x, d.surface->small, d.surface->big, o);
    written.push_back(file);
  }
  return written;
}

}  // namespace grancyl::client
