#include "grancyl/plot/colour_map.hpp"

#include <algorithm>
#include <cmath>

namespace grancyl::plot {
namespace {

constexpr Rgb kFullBlue{30, 60, 200};
constexpr Rgb kFullRed{205, 25, 25};

std::uint8_t mix(std::uint8_t a, std::uint8_t b, double t) {
  return static_cast<std::uint8_t>(std::lround(a + (b - a) * t));
}

Rgb mix(Rgb a, Rgb b, double t) {
  return {mix(a.r, b.r, t), mix(a.g, b.g, t), mix(a.b, b.b, t)};
}

}  // namespace

Rgb diverging_colour(double t) {
  if (!std::isfinite(t)) t = 0;
  t = std::clamp(t, -1.0, 1.0);
  return t < 0 ? mix(colours::kWhite, kFullBlue, -t) : mix(colours::kWhite, kFullRed, t);
}

double FractionColourMap::scale_position(double value) const {
  if (value < centre) return centre > lo ? -std::min(1.0, (centre - value) / (centre - lo)) : -1.0;
  if (value > centre) return hi > centre ? std::min(1.0, (value - centre) / (hi - centre)) : 1.0;
  return 0.0;
}

Rgb FractionColourMap::operator()(double value) const {
  if (!std::isfinite(value) || value < 0) return no_data;
  return diverging_colour(scale_position(value));
}

}  // namespace grancyl::plot
