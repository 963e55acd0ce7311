// Diverging blue -> white -> red colour map for the big-particle volume fraction: blue where
// small particles are over-represented, red where big ones are, white at the reference
// fraction (by default the mean of the data, i.e. the well-mixed value).
#pragma once

#include "grancyl/plot/canvas.hpp"

namespace grancyl::plot {

// t in [-1, 1]: -1 full blue, 0 white, +1 full red (clamped).
Rgb diverging_colour(double t);

struct FractionColourMap {
  double lo = 0.0, centre = 0.5, hi = 1.0;  // lo < centre < hi
  Rgb no_data = colours::kLightGrey;

  // Values below zero or not finite mean "no data".
  Rgb operator()(double value) const;
  // Position of `value` on the diverging scale, in [-1, 1].
  double scale_position(double value) const;
};

}  // namespace grancyl::plot
