#include "grancyl/plot/legend.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "grancyl/plot/text.hpp"

namespace grancyl::plot {

namespace {

constexpr int padding(int s) {
  return 3 * s;
}
constexpr int sample_width(int s) {
  return 12 * s;
}
int row_height(int s) {
  return text_height(s) + 3 * s;
}

}  // namespace

Size legend_size(const std::vector<LegendEntry>& entries, int s) {
  if (entries.empty()) return {};
  int widest = 0;
  for (const auto& e : entries) widest = std::max(widest, text_width(e.label, s));
  return {padding(s) + sample_width(s) + padding(s) + widest + padding(s),
          padding(s) + static_cast<int>(entries.size()) * row_height(s) - 3 * s + padding(s)};
}

Rect place_legend(const Rect& area, Size size, const std::vector<std::pair<int, int>>& data_pixels,
                  int inset) {
  const int left = area.x0 + inset, right = area.x1 - inset - size.width;
  const int top = area.y0 + inset, bottom = area.y1 - inset - size.height;
  const Rect corners[4] = {{right, top, right + size.width, top + size.height},
                           {left, top, left + size.width, top + size.height},
                           {right, bottom, right + size.width, bottom + size.height},
                           {left, bottom, left + size.width, bottom + size.height}};
  Rect best = corners[0];
  std::size_t fewest = static_cast<std::size_t>(-1);
  for (const Rect& r : corners) {
    std::size_t covered = 0;
    for (const auto& [x, y] : data_pixels) covered += r.contains(x, y) ? 1 : 0;
    if (covered < fewest) fewest = covered, best = r;
  }
  return best;
}

Rect draw_legend(Canvas& canvas, int right, int top, const std::vector<LegendEntry>& entries,
                 int s) {
  if (entries.empty()) return {right, top, right, top};
  const int pad = padding(s), sample = sample_width(s), row = row_height(s);
  const Size size = legend_size(entries, s);
  const Rect box{right - size.width, top, right, top + size.height};
  canvas.fill_rect(box, colours::kWhite);
  canvas.outline_rect(box, colours::kGrey);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    const int y = top + pad + static_cast<int>(i) * row + text_height(s) / 2;
    const int x0 = box.x0 + pad;
    if (e.kind == LegendEntry::Kind::kLine)
      canvas.line(x0, y, x0 + sample, y, e.colour, std::max(1, static_cast<int>(e.size)));
    else
      canvas.disc(x0 + sample / 2.0, y, e.size, e.colour);
    draw_text(canvas, x0 + sample + pad, y, e.label, colours::kBlack, s, HAlign::kLeft,
              VAlign::kMiddle);
  }
  return box;
}

void draw_colour_bar(Canvas& canvas, Rect bar, const FractionColourMap& map,
                     const std::string& label, int s) {
  const int rows = bar.height();
  for (int r = 0; r < rows; ++r) {
    const double t = rows > 1 ? 1.0 - 2.0 * r / (rows - 1) : 0.0;
    canvas.fill_rect({bar.x0, bar.y0 + r, bar.x1, bar.y0 + r + 1}, diverging_colour(t));
  }
  canvas.outline_rect({bar.x0 - 1, bar.y0 - 1, bar.x1 + 1, bar.y1 + 1}, colours::kBlack);
  const double values[3] = {map.hi, map.centre, map.lo};
  const int ys[3] = {bar.y0, (bar.y0 + bar.y1 - 1) / 2, bar.y1 - 1};
  int widest = 0;
  for (int i = 0; i < 3; ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", values[i]);
    canvas.hline(bar.x1, bar.x1 + 2 * s, ys[i], colours::kBlack);
    draw_text(canvas, bar.x1 + 3 * s, ys[i], buf, colours::kBlack, s, HAlign::kLeft,
              VAlign::kMiddle);
    widest = std::max(widest, text_width(buf, s));
  }
  if (!label.empty())
    draw_text_up(canvas, bar.x1 + 5 * s + widest + text_height(s) / 2, (bar.y0 + bar.y1) / 2, label,
                 colours::kBlack, s);
}

}  // namespace grancyl::plot
