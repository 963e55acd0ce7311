// A raster canvas of 8-bit RGB pixels with the few drawing primitives the figures need.
// Coordinates are pixels, x to the right and y downwards, origin at the top-left corner.
// Everything drawn is clipped to the canvas and to the current clip rectangle.
#pragma once

#include <cstdint>
#include <vector>

namespace grancyl::plot {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

namespace colours {
inline constexpr Rgb kWhite{255, 255, 255};
inline constexpr Rgb kBlack{0, 0, 0};
inline constexpr Rgb kGrey{128, 128, 128};
inline constexpr Rgb kLightGrey{215, 215, 215};
inline constexpr Rgb kRed{215, 25, 28};
inline constexpr Rgb kBlue{33, 102, 172};
inline constexpr Rgb kGreen{26, 150, 65};
inline constexpr Rgb kOrange{240, 140, 0};
inline constexpr Rgb kPurple{120, 60, 160};
}  // namespace colours

// Half-open pixel rectangle [x0, x1) x [y0, y1).
struct Rect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

class Canvas {
 public:
  Canvas(int width, int height, Rgb background = colours::kWhite);

  int width() const { return width_; }
  int height() const { return height_; }
  Rgb at(int x, int y) const;  // throws std::out_of_range off the canvas
  const std::vector<std::uint8_t>& rgb() const { return pixels_; }  // rows top-down, RGB
  // The same bytes, writable, for code that fills whole rows itself (the sphere renderer);
  // writes through it ignore the clip rectangle.
  std::uint8_t* pixel_data() { return pixels_.data(); }

  void set_clip(Rect clip);  // intersected with the canvas
  void reset_clip();

  void set(int x, int y, Rgb c);
  // Mixes c into the pixel with weight alpha, clamped to [0, 1]; clipped like set.
  void blend(int x, int y, Rgb c, double alpha);
  void fill_rect(Rect r, Rgb c);
  void outline_rect(Rect r, Rgb c, int thickness = 1);
  void hline(int x0, int x1, int y, Rgb c);  // inclusive ends
  void vline(int x, int y0, int y1, Rgb c);  // inclusive ends
  // A straight segment between pixel centres; thickness > 1 stamps a square brush.
  void line(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1);
  void disc(double cx, double cy, double radius, Rgb c);

 private:
  int width_, height_;
  Rect clip_;
  std::vector<std::uint8_t> pixels_;
};

}  // namespace grancyl::plot
