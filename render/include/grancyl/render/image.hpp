// An 8-bit RGB raster and its PNG file form (libpng). The renderer draws into these; tests and
// tools read PNG files back with read_png.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace grancyl::render {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

// Row-major, top row first, 3 bytes per pixel.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;

  Image() = default;
  Image(int w, int h, Rgb fill = {});
  Rgb at(int x, int y) const {
    const std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
    return {p[0], p[1], p[2]};
  }
  void set(int x, int y, Rgb c) {
    std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
  // Mixes c into the pixel with weight alpha in [0, 1]; outside the image does nothing.
  void blend(int x, int y, Rgb c, double alpha);
};

// Writes an 8-bit RGB PNG; the file appears complete or not at all (written beside it, then
// renamed). Throws std::runtime_error naming the file.
void write_png(const Image& image, const std::filesystem::path& file);

// Reads any 8- or 16-bit PNG (grey, palette, RGB, with or without alpha, alpha dropped) as
// 8-bit RGB. Throws std::runtime_error naming the file.
Image read_png(const std::filesystem::path& file);

}  // namespace grancyl::render
