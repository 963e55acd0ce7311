#include "grancyl/plot/canvas.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace grancyl::plot {

Canvas::Canvas(int width, int height, Rgb background)
    : width_(width), height_(height), clip_{0, 0, width, height} {
  if (width <= 0 || height <= 0) throw std::invalid_argument("canvas size must be positive");
  pixels_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  for (std::size_t i = 0; i < pixels_.size(); i += 3) {
    pixels_[i] = background.r;
    pixels_[i + 1] = background.g;
    pixels_[i + 2] = background.b;
  }
}

Rgb Canvas::at(int x, int y) const {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) throw std::out_of_range("pixel off canvas");
  const std::size_t i = (static_cast<std::size_t>(y) * width_ + x) * 3;
  return {pixels_[i], pixels_[i + 1], pixels_[i + 2]};
}

void Canvas::set_clip(Rect clip) {
  clip_ = {std::max(clip.x0, 0), std::max(clip.y0, 0), std::min(clip.x1, width_),
           std::min(clip.y1, height_)};
}

void Canvas::reset_clip() {
  clip_ = {0, 0, width_, height_};
}

void Canvas::set(int x, int y, Rgb c) {
  if (!clip_.contains(x, y)) return;
  const std::size_t i = (static_cast<std::size_t>(y) * width_ + x) * 3;
  pixels_[i] = c.r;
  pixels_[i + 1] = c.g;
  pixels_[i + 2] = c.b;
}

void Canvas::blend(int x, int y, Rgb c, double alpha) {
  if (!clip_.contains(x, y) || !(alpha > 0)) return;
  alpha = std::min(alpha, 1.0);
  std::uint8_t* p = &pixels_[(static_cast<std::size_t>(y) * width_ + x) * 3];
  const std::uint8_t src[3] = {c.r, c.g, c.b};
  for (int k = 0; k < 3; ++k)
    p[k] = static_cast<std::uint8_t>(std::lround(p[k] + alpha * (src[k] - p[k])));
}

void Canvas::fill_rect(Rect r, Rgb c) {
  const int x0 = std::max(r.x0, clip_.x0), x1 = std::min(r.x1, clip_.x1);
  const int y0 = std::max(r.y0, clip_.y0), y1 = std::min(r.y1, clip_.y1);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) set(x, y, c);
}

void Canvas::outline_rect(Rect r, Rgb c, int thickness) {
  for (int t = 0; t < thickness; ++t) {
    hline(r.x0 - t, r.x1 - 1 + t, r.y0 - t, c);
    hline(r.x0 - t, r.x1 - 1 + t, r.y1 - 1 + t, c);
    vline(r.x0 - t, r.y0 - t, r.y1 - 1 + t, c);
    vline(r.x1 - 1 + t, r.y0 - t, r.y1 - 1 + t, c);
  }
}

void Canvas::hline(int x0, int x1, int y, Rgb c) {
  if (x0 > x1) std::swap(x0, x1);
  for (int x = x0; x <= x1; ++x) set(x, y, c);
}

void Canvas::vline(int x, int y0, int y1, Rgb c) {
  if (y0 > y1) std::swap(y0, y1);
  for (int y = y0; y <= y1; ++y) set(x, y, c);
}

void Canvas::line(double x0, double y0, double x1, double y1, Rgb c, int thickness) {
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) return;
  // Segments far outside the canvas would take needlessly many steps; limit them.
  const double big = 4.0 * (width_ + height_);
  x0 = std::clamp(x0, -big, big);
  x1 = std::clamp(x1, -big, big);
  y0 = std::clamp(y0, -big, big);
  y1 = std::clamp(y1, -big, big);
  const int steps = static_cast<int>(std::ceil(std::max(std::abs(x1 - x0), std::abs(y1 - y0))));
  const int lo = -(thickness - 1) / 2, hi = thickness / 2;
  for (int i = 0; i <= steps; ++i) {
    const double t = steps == 0 ? 0.0 : static_cast<double>(i) / steps;
    const int x = static_cast<int>(std::lround(x0 + t * (x1 - x0)));
    const int y = static_cast<int>(std::lround(y0 + t * (y1 - y0)));
    for (int dy = lo; dy <= hi; ++dy)
      for (int dx = lo; dx <= hi; ++dx) set(x + dx, y + dy, c);
  }
}

void Canvas::disc(double cx, double cy, double radius, Rgb c) {
  if (!std::isfinite(cx) || !std::isfinite(cy) || radius <= 0) return;
  const int x0 = static_cast<int>(std::floor(cx - radius)),
            x1 = static_cast<int>(std::ceil(cx + radius));
  const int y0 = static_cast<int>(std::floor(cy - radius)),
            y1 = static_cast<int>(std::ceil(cy + radius));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
      if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= radius * radius) set(x, y, c);
}

}  // namespace grancyl::plot
