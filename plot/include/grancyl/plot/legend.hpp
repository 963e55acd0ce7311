// Legends for series plots and the colour bar for space-time plots.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "grancyl/plot/canvas.hpp"
#include "grancyl/plot/colour_map.hpp"

namespace grancyl::plot {

struct LegendEntry {
  enum class Kind { kLine, kPoint };
  std::string label;
  Rgb colour;
  Kind kind = Kind::kLine;
  double size = 2;  // line thickness or point radius, pixels
};

// Width and height of the legend box for these entries.
struct Size {
  int width = 0, height = 0;
};
Size legend_size(const std::vector<LegendEntry>& entries, int font_scale = 2);

// The corner of `area` (inset by `inset`) where a legend of `size` covers the fewest of the
// given data pixels, top-right winning ties; returns the box to draw into.
Rect place_legend(const Rect& area, Size size, const std::vector<std::pair<int, int>>& data_pixels,
                  int inset);

// A boxed legend whose top-right corner is (right, top). Returns the box drawn.
Rect draw_legend(Canvas& canvas, int right, int top, const std::vector<LegendEntry>& entries,
                 int font_scale = 2);

// A vertical colour bar filling `bar` (hi at the top, lo at the bottom) with tick labels at
// lo, centre and hi to its right and `label` turned upright beside them.
void draw_colour_bar(Canvas& canvas, Rect bar, const FractionColourMap& map,
                     const std::string& label, int font_scale = 2);

}  // namespace grancyl::plot
