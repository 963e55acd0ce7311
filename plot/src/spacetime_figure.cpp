#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "grancyl/plot/colour_map.hpp"
#include "grancyl/plot/figures.hpp"
#include "grancyl/plot/legend.hpp"
#include "grancyl/plot/png_file.hpp"
#include "grancyl/plot/text.hpp"

namespace grancyl::plot {
namespace {

bool has_data(double v) {
  return std::isfinite(v) && v >= 0;
}

double mean_of_data(const std::vector<std::vector<double>>& columns) {
  double sum = 0;
  std::size_t n = 0;
  for (const auto& c : columns)
    for (double v : c)
      if (has_data(v)) sum += v, ++n;
  return n ? sum / n : 0.5;
}

FractionColourMap colour_map_for(const std::vector<std::vector<double>>& columns,
                                 const SpacetimeOptions& o) {
  FractionColourMap map{o.lo, std::isfinite(o.centre) ? o.centre : mean_of_data(columns), o.hi};
  const double margin = 1e-6 * std::max(1e-6, map.hi - map.lo);
  map.centre = std::clamp(map.centre, map.lo + margin, map.hi - margin);
  return map;
}

// Time edges between which each column is drawn: midpoints between samples, and half a gap
// beyond the first and last.
std::vector<double> cell_edges(const std::vector<double>& t) {
  std::vector<double> e(t.size() + 1);
  const std::size_t n = t.size();
  for (std::size_t i = 1; i < n; ++i) e[i] = 0.5 * (t[i - 1] + t[i]);
  const double first_gap = n > 1 ? t[1] - t[0] : 1.0;
  const double last_gap = n > 1 ? t[n - 1] - t[n - 2] : 1.0;
  e[0] = t[0] - 0.5 * first_gap;
  e[n] = t[n - 1] + 0.5 * last_gap;
  return e;
}

}  // namespace

Figure render_spacetime(const std::vector<std::vector<double>>& columns,
                        const std::vector<double>& revolutions, double y_extent,
                        const std::string& title, const std::string& ylabel,
                        const SpacetimeOptions& o) {
  if (columns.size() != revolutions.size())
    throw std::invalid_argument("space-time plot: one revolution value per column needed");
  if (!(y_extent > 0)) throw std::invalid_argument("space-time plot: y extent must be positive");
  const int s = o.font_scale;
  const Rect area{36 * s + text_height(s), 10 * s + text_height(s),
                  o.width - 52 * s - text_height(s), o.height - 14 * s - 2 * text_height(s)};
  if (area.width() < 8 || area.height() < 8)
    throw std::invalid_argument("space-time plot: picture too small");

  std::vector<double> edges =
      revolutions.empty() ? std::vector<double>{0, 1} : cell_edges(revolutions);
  const Range x{edges.front(), edges.back()};
  const Range y = o.origin_at_top ? Range{y_extent, 0} : Range{0, y_extent};
  Figure fig{Canvas(o.width, o.height), Axes(area, x, y)};
  const FractionColourMap map = colour_map_for(columns, o);
  fig.canvas.fill_rect(area, map.no_data);

  for (int px = area.x0; px < area.x1; ++px) {
    const double t = fig.axes.x_at(px);
    const auto it = std::upper_bound(edges.begin(), edges.end(), t);
    if (it == edges.begin() || it == edges.end()) continue;
    const auto& col = columns[static_cast<std::size_t>(it - edges.begin() - 1)];
    if (col.empty()) continue;
    const int n = static_cast<int>(col.size());
    for (int py = area.y0; py < area.y1; ++py) {
      // Pixel row py covers data heights around y_at(py); which bin of the column is that?
      const double pos = fig.axes.y_at(py) / y_extent;
      const int bin = std::clamp(static_cast<int>(std::floor(pos * n)), 0, n - 1);
      fig.canvas.set(px, py, map(col[static_cast<std::size_t>(bin)]));
    }
  }

  fig.axes.draw(fig.canvas, {title, o.xlabel, ylabel}, s);
  const Rect bar{area.x1 + 8 * s, area.y0, area.x1 + 16 * s, area.y1};
  draw_colour_bar(fig.canvas, bar, map, o.colour_label, s);
  return fig;
}

Axes write_spacetime_png(const std::filesystem::path& path,
                         const std::vector<std::vector<double>>& columns,
                         const std::vector<double>& revolutions, double y_extent,
                         const std::string& title, const std::string& ylabel,
                         const SpacetimeOptions& options) {
  Figure fig = render_spacetime(columns, revolutions, y_extent, title, ylabel, options);
  write_png(path, fig.canvas);
  return fig.axes;
}

}  // namespace grancyl::plot
