// The renderer's built-in bitmap font: 5x7 capitals, digits and punctuation in a 6x8 cell.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "grancyl/render/image.hpp"

namespace grancyl::render::font {

inline constexpr int kGlyphWidth = 5, kGlyphHeight = 7;
inline constexpr int kCellWidth = 6, kCellHeight = 8;

// Rows of one glyph, top first; bit 4 is the leftmost column. Lower case maps to upper case;
// characters without a glyph draw as '?'.
const std::array<std::uint8_t, kGlyphHeight>& glyph(char c);

// Pixel size of a text line at the given integer scale.
inline int text_width(std::string_view s, int scale) {
  return s.empty() ? 0 : (static_cast<int>(s.size()) * kCellWidth - 1) * scale;
}
inline int text_height(int scale) {
  return kGlyphHeight * scale;
}

// Draws text with its top-left corner at (x, y), clipped to the image. A shadow colour, when
// given, is drawn one pixel (times scale / 2) down and right first.
void draw_text(Image& img, int x, int y, std::string_view s, int scale, Rgb colour);
void draw_text_shadowed(Image& img, int x, int y, std::string_view s, int scale, Rgb colour,
                        Rgb shadow);

}  // namespace grancyl::render::font
