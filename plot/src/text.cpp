#include "grancyl/plot/text.hpp"

#include "font5x7.hpp"

namespace grancyl::plot {

int text_width(std::string_view text, int scale) {
  if (text.empty()) return 0;
  return (static_cast<int>(text.size()) * font::kAdvance - 1) * scale;
}

int text_height(int scale) {
  return font::kGlyphHeight * scale;
}

void draw_text(Canvas& canvas, int x, int y, std::string_view text, Rgb colour, int scale, HAlign h,
               VAlign v) {
  const int w = text_width(text, scale), ht = text_height(scale);
  if (h == HAlign::kCentre) x -= w / 2;
  if (h == HAlign::kRight) x -= w;
  if (v == VAlign::kMiddle) y -= ht / 2;
  if (v == VAlign::kBottom) y -= ht;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const int gx = x + static_cast<int>(i) * font::kAdvance * scale;
    for (int row = 0; row < font::kGlyphHeight; ++row) {
      const auto bits = font::glyph_row(text[i], row);
      for (int col = 0; col < font::kGlyphWidth; ++col) {
        if (!(bits & (1u << (font::kGlyphWidth - 1 - col)))) continue;
        canvas.fill_rect(
            {gx + col * scale, y + row * scale, gx + (col + 1) * scale, y + (row + 1) * scale},
            colour);
      }
    }
  }
}

void draw_text_up(Canvas& canvas, int cx, int cy, std::string_view text, Rgb colour, int scale) {
  const int w = text_width(text, scale), ht = text_height(scale);
  // The unrotated text occupies [0, w) x [0, ht); it is turned so that its baseline runs
  // upwards: unrotated (u, v) lands at (left + v, bottom - u).
  const int left = cx - ht / 2, bottom = cy + w / 2;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const int gu = static_cast<int>(i) * font::kAdvance * scale;
    for (int row = 0; row < font::kGlyphHeight; ++row) {
      const auto bits = font::glyph_row(text[i], row);
      for (int col = 0; col < font::kGlyphWidth; ++col) {
        if (!(bits & (1u << (font::kGlyphWidth - 1 - col)))) continue;
        const int u = gu + col * scale, v = row * scale;
        canvas.fill_rect({left + v, bottom - u - scale, left + v + scale, bottom - u}, colour);
      }
    }
  }
}

}  // namespace grancyl::plot
