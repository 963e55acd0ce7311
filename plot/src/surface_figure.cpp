#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "grancyl/plot/figures.hpp"
#include "grancyl/plot/legend.hpp"
#include "grancyl/plot/png_file.hpp"
#include "grancyl/plot/text.hpp"

namespace grancyl::plot {
namespace {

// Widens the range with the finer scale (data units per pixel) so both scales agree.
void equalise_scales(Range& x, Range& y, const Rect& area) {
  const double ux = (x.hi - x.lo) / (area.width() - 1), uy = (y.hi - y.lo) / (area.height() - 1);
  if (ux > uy) {
    const double half = 0.5 * ux * (area.height() - 1), mid = 0.5 * (y.lo + y.hi);
    y = {mid - half, mid + half};
  } else {
    const double half = 0.5 * uy * (area.width() - 1), mid = 0.5 * (x.lo + x.hi);
    x = {mid - half, mid + half};
  }
}

}  // namespace

Figure render_surface_profile(const std::vector<double>& x, const std::vector<double>& small,
                              const std::vector<double>& big, const SurfaceOptions& o) {
  if (small.size() != x.size() || big.size() != x.size())
    throw std::invalid_argument("surface profile: small and big need one height per x");
  const int s = o.font_scale;
  const Rect area{40 * s + text_height(s), 10 * s + text_height(s), o.width - 12 * s,
                  o.height - 14 * s - 2 * text_height(s)};
  if (area.width() < 8 || area.height() < 8)
    throw std::invalid_argument("surface profile: picture too small");

  Range xr = finite_range(x);
  Range yr{INFINITY, -INFINITY};
  for (std::size_t i = 0; i < x.size(); ++i)
    for (double v : {small[i], big[i]})
      if (std::isfinite(v)) yr.lo = std::min(yr.lo, v), yr.hi = std::max(yr.hi, v);
  if (yr.lo > yr.hi) yr = {0, 1};
  xr = nice_range(xr.lo, xr.hi);
  yr = nice_range(yr.lo, yr.hi);
  if (o.equal_aspect) equalise_scales(xr, yr, area);
  Figure fig{Canvas(o.width, o.height), Axes(area, xr, yr)};

  const Axes& ax = fig.axes;
  fig.canvas.set_clip(area);
  // Big points first: where both coincide, the small point stays visible on top.
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(big[i]))
      fig.canvas.disc(ax.px(x[i]), ax.py(big[i]), o.big_radius, kBigColour);
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(small[i]))
      fig.canvas.disc(ax.px(x[i]), ax.py(small[i]), o.small_radius, kSmallColour);
  fig.canvas.reset_clip();

  ax.draw(fig.canvas, {o.title, o.xlabel, o.ylabel}, s);
  const std::vector<LegendEntry> entries{
      {"big", kBigColour, LegendEntry::Kind::kPoint, o.big_radius},
      {"small", kSmallColour, LegendEntry::Kind::kPoint, o.small_radius}};
  std::vector<std::pair<int, int>> data_pixels;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (double v : {small[i], big[i]})
      if (std::isfinite(x[i]) && std::isfinite(v))
        data_pixels.emplace_back(static_cast<int>(std::lround(ax.px(x[i]))),
                                 static_cast<int>(std::lround(ax.py(v))));
  const Rect box = place_legend(area, legend_size(entries, s), data_pixels, 4 * s);
  draw_legend(fig.canvas, box.x1, box.y0, entries, s);
  return fig;
}

Axes write_surface_profile_png(const std::filesystem::path& path, const std::vector<double>& x,
                               const std::vector<double>& small, const std::vector<double>& big,
                               const SurfaceOptions& options) {
  Figure fig = render_surface_profile(x, small, big, options);
  write_png(path, fig.canvas);
  return fig.axes;
}

}  // namespace grancyl::plot
