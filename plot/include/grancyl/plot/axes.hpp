// Linear axes: data-to-pixel mapping for a plot area, "nice" tick positions and labels.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "grancyl/plot/canvas.hpp"

namespace grancyl::plot {

struct Range {
  double lo = 0, hi = 1;
};

struct Ticks {
  std::vector<double> values;
  double step = 1;
};

// Ticks inside [lo, hi] spaced 1, 2 or 5 times a power of ten, about `target` of them.
Ticks nice_ticks(double lo, double hi, int target = 6);
// [lo, hi] widened outwards to whole tick steps (a degenerate range is widened first).
Range nice_range(double lo, double hi, int target = 6);
// Finite values' extent; {0, 1} when there are none.
Range finite_range(std::span<const double> values);
// A tick label with as many decimals as the tick step needs ("0.25" for step 0.05 is "0.25").
std::string format_tick(double value, double step);

struct AxisLabels {
  std::string title, xlabel, ylabel;
};

class Axes {
 public:
  Axes(Rect area, Range x, Range y);

  // Data to pixel: x.lo maps to the area's first column, x.hi to its last; y.hi to the top row.
  // A range with lo > hi runs the other way (y.lo > y.hi puts y.lo at the bottom still, so a
  // depth axis is Range{depth, 0}).
  double px(double x) const;
  double py(double y) const;
  // Pixel column or row (centre) back to data.
  double x_at(double px) const;
  double y_at(double py) const;

  const Rect& area() const { return area_; }
  const Range& x_range() const { return x_; }
  const Range& y_range() const { return y_; }

  // Frame just outside the area, outward ticks with labels, axis labels and the title.
  void draw(Canvas& canvas, const AxisLabels& labels, int font_scale = 2) const;

 private:
  Rect area_;
  Range x_, y_;
};

}  // namespace grancyl::plot
