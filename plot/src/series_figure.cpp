#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "grancyl/plot/figures.hpp"
#include "grancyl/plot/legend.hpp"
#include "grancyl/plot/png_file.hpp"
#include "grancyl/plot/text.hpp"

namespace grancyl::plot {

Rgb series_colour(std::size_t i) {
  static constexpr std::array<Rgb, 6> kPalette{colours::kBlue,   colours::kRed,    colours::kGreen,
                                               colours::kOrange, colours::kPurple, colours::kBlack};
  return kPalette[i % kPalette.size()];
}

Figure render_series(const std::vector<double>& x, const std::vector<std::vector<double>>& series,
                     const std::vector<std::string>& labels, const SeriesOptions& o) {
  for (const auto& ys : series)
    if (ys.size() != x.size())
      throw std::invalid_argument("series plot: every series needs one value per x");
  const int s = o.font_scale;
  const Rect area{40 * s + text_height(s), 10 * s + text_height(s), o.width - 12 * s,
                  o.height - 14 * s - 2 * text_height(s)};
  if (area.width() < 8 || area.height() < 8)
    throw std::invalid_argument("series plot: picture too small");

  const Range xr = finite_range(x);
  Range yr{INFINITY, -INFINITY};
  for (const auto& ys : series) {
    const Range r = finite_range(ys);
    if (std::any_of(ys.begin(), ys.end(), [](double v) { return std::isfinite(v); }))
      yr.lo = std::min(yr.lo, r.lo), yr.hi = std::max(yr.hi, r.hi);
  }
  if (yr.lo > yr.hi) yr = {0, 1};
  if (o.include_zero) yr.lo = std::min(yr.lo, 0.0), yr.hi = std::max(yr.hi, 0.0);
  Figure fig{Canvas(o.width, o.height),
             Axes(area, nice_range(xr.lo, xr.hi), nice_range(yr.lo, yr.hi))};

  const Axes& ax = fig.axes;
  if (ax.y_range().lo < 0 && ax.y_range().hi > 0) {  // a faint zero line
    const int y0 = static_cast<int>(std::lround(ax.py(0)));
    fig.canvas.hline(area.x0, area.x1 - 1, y0, colours::kLightGrey);
  }
  fig.canvas.set_clip(area);
  for (std::size_t k = 0; k < series.size(); ++k) {
    const Rgb c = series_colour(k);
    const auto& ys = series[k];
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!std::isfinite(x[i]) || !std::isfinite(ys[i])) continue;
      const bool prev = i > 0 && std::isfinite(x[i - 1]) && std::isfinite(ys[i - 1]);
      const bool next = i + 1 < x.size() && std::isfinite(x[i + 1]) && std::isfinite(ys[i + 1]);
      if (prev)
        fig.canvas.line(ax.px(x[i - 1]), ax.py(ys[i - 1]), ax.px(x[i]), ax.py(ys[i]), c,
                        o.line_width);
      else if (!next)
        fig.canvas.disc(ax.px(x[i]), ax.py(ys[i]), o.line_width + 1, c);  // lone point
    }
  }
  fig.canvas.reset_clip();

  ax.draw(fig.canvas, {o.title, o.xlabel, o.ylabel}, s);
  std::vector<LegendEntry> entries;
  for (std::size_t k = 0; k < series.size() && k < labels.size(); ++k)
    if (!labels[k].empty())
      entries.push_back({labels[k], series_colour(k), LegendEntry::Kind::kLine,
                         static_cast<double>(o.line_width)});
  std::vector<std::pair<int, int>> data_pixels;
  for (const auto& ys : series)
    for (std::size_t i = 0; i < x.size(); ++i)
      if (std::isfinite(x[i]) && std::isfinite(ys[i]))
        data_pixels.emplace_back(static_cast<int>(std::lround(ax.px(x[i]))),
                                 static_cast<int>(std::lround(ax.py(ys[i]))));
  const Rect box = place_legend(area, legend_size(entries, s), data_pixels, 4 * s);
  draw_legend(fig.canvas, box.x1, box.y0, entries, s);
  return fig;
}

Axes write_series_png(const std::filesystem::path& path, const std::vector<double>& x,
                      const std::vector<std::vector<double>>& series,
                      const std::vector<std::string>& labels, const SeriesOptions& options) {
  Figure fig = render_series(x, series, labels, options);
  write_png(path, fig.canvas);
  return fig.axes;
}

}  // namespace grancyl::plot
