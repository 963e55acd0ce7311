#include "grancyl/plot/axes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "grancyl/plot/text.hpp"

namespace grancyl::plot {
namespace {

void widen_if_degenerate(double& lo, double& hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (std::abs(hi - lo) <= 1e-12 * std::max(1.0, std::abs(lo))) {
    const double pad = lo == 0 ? 0.5 : 0.05 * std::abs(lo);
    lo -= pad;
    hi += pad;
  }
}

double nice_step(double lo, double hi, int target) {
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double m = norm < 1.5 ? 1 : norm < 3.5 ? 2 : norm < 7.5 ? 5 : 10;
  return m * mag;
}

}  // namespace

Ticks nice_ticks(double lo, double hi, int target) {
  widen_if_degenerate(lo, hi);
  if (lo > hi) std::swap(lo, hi);
  Ticks t;
  t.step = nice_step(lo, hi, target);
  const double eps = 1e-9 * t.step;
  for (double k = std::ceil((lo - eps) / t.step); k * t.step <= hi + eps; k += 1) {
    const double v = k * t.step;
    t.values.push_back(std::abs(v) < eps ? 0.0 : v);
  }
  return t;
}

Range nice_range(double lo, double hi, int target) {
  widen_if_degenerate(lo, hi);
  if (lo > hi) std::swap(lo, hi);
  const double step = nice_step(lo, hi, target);
  const double eps = 1e-9 * step;
  return {std::floor((lo + eps) / step) * step, std::ceil((hi - eps) / step) * step};
}

Range finite_range(std::span<const double> values) {
  Range r{INFINITY, -INFINITY};
  for (double v : values)
    if (std::isfinite(v)) r.lo = std::min(r.lo, v), r.hi = std::max(r.hi, v);
  if (r.lo > r.hi) return {0, 1};
  return r;
}

std::string format_tick(double value, double step) {
  char buf[64];
  if (std::abs(value) >= 1e6 || (step < 1e-4 && value != 0)) {
    std::snprintf(buf, sizeof buf, "%g", value);
  } else {
    const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
    std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  }
  std::string s = buf;
  if (s == "-0" || s.find_first_not_of("-0.") == std::string::npos) s.erase(0, s[0] == '-');
  return s;
}

Axes::Axes(Rect area, Range x, Range y) : area_(area), x_(x), y_(y) {
  widen_if_degenerate(x_.lo, x_.hi);
  widen_if_degenerate(y_.lo, y_.hi);
}

double Axes::px(double x) const {
  return area_.x0 + (x - x_.lo) / (x_.hi - x_.lo) * (area_.width() - 1);
}

double Axes::py(double y) const {
  return area_.y0 + (y_.hi - y) / (y_.hi - y_.lo) * (area_.height() - 1);
}

double Axes::x_at(double p) const {
  return x_.lo + (p - area_.x0) / (area_.width() - 1) * (x_.hi - x_.lo);
}

double Axes::y_at(double p) const {
  return y_.hi - (p - area_.y0) / (area_.height() - 1) * (y_.hi - y_.lo);
}

void Axes::draw(Canvas& canvas, const AxisLabels& labels, int s) const {
  const Rgb ink = colours::kBlack;
  canvas.outline_rect({area_.x0 - 1, area_.y0 - 1, area_.x1 + 1, area_.y1 + 1}, ink);
  const int tick = 3 * s, gap = 2 * s;

  const Ticks xt = nice_ticks(x_.lo, x_.hi, std::max(2, area_.width() / (45 * s)));
  for (double v : xt.values) {
    const int x = static_cast<int>(std::lround(px(v)));
    canvas.vline(x, area_.y1, area_.y1 + tick, ink);
    draw_text(canvas, x, area_.y1 + tick + gap, format_tick(v, xt.step), ink, s, HAlign::kCentre);
  }
  const Ticks yt = nice_ticks(y_.lo, y_.hi, std::max(2, area_.height() / (25 * s)));
  int widest = 0;
  for (double v : yt.values) {
    const int y = static_cast<int>(std::lround(py(v)));
    canvas.hline(area_.x0 - 1 - tick, area_.x0 - 1, y, ink);
    const std::string label = format_tick(v, yt.step);
    widest = std::max(widest, text_width(label, s));
    draw_text(canvas, area_.x0 - 1 - tick - gap, y, label, ink, s, HAlign::kRight, VAlign::kMiddle);
  }

  const int cx = (area_.x0 + area_.x1) / 2, cy = (area_.y0 + area_.y1) / 2;
  if (!labels.xlabel.empty())
    draw_text(canvas, cx, area_.y1 + tick + 2 * gap + text_height(s), labels.xlabel, ink, s,
              HAlign::kCentre);
  if (!labels.ylabel.empty()) {
    const int x = area_.x0 - 1 - tick - 2 * gap - widest - text_height(s) / 2;
    draw_text_up(canvas, x, cy, labels.ylabel, ink, s);
  }
  if (!labels.title.empty())
    draw_text(canvas, cx, area_.y0 - 1 - 3 * gap, labels.title, ink, s, HAlign::kCentre,
              VAlign::kBottom);
}

}  // namespace grancyl::plot
