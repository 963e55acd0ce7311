// Text in the built-in 5x7 bitmap font, scaled by whole pixels.
#pragma once

#include <string_view>

#include "grancyl/plot/canvas.hpp"

namespace grancyl::plot {

enum class HAlign { kLeft, kCentre, kRight };
enum class VAlign { kTop, kMiddle, kBottom };

int text_width(std::string_view text, int scale = 1);  // pixels, no trailing spacing
int text_height(int scale = 1);

// Horizontal text; (x, y) is the anchor chosen by the alignments.
void draw_text(Canvas& canvas, int x, int y, std::string_view text, Rgb colour, int scale = 1,
               HAlign h = HAlign::kLeft, VAlign v = VAlign::kTop);

// Text turned 90 degrees anticlockwise (read bottom to top), centred on (cx, cy).
void draw_text_up(Canvas& canvas, int cx, int cy, std::string_view text, Rgb colour, int scale = 1);

}  // namespace grancyl::plot
