// A 5x7 bitmap font for printable ASCII (32..126), drawn for grancyl's plots.
#pragma once

#include <cstdint>

namespace grancyl::plot::font {

inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 7;
inline constexpr int kAdvance = 6;  // glyph width plus one column of spacing

// Row `row` (0 = top) of the glyph for `c`: bit 4 is the leftmost column. Characters outside
// printable ASCII are drawn as '?'.
std::uint8_t glyph_row(char c, int row);

}  // namespace grancyl::plot::font
