// Canvas <-> PNG file (8-bit RGB) through libpng.
#pragma once

#include <filesystem>

#include "grancyl/plot/canvas.hpp"

namespace grancyl::plot {

// Writes the canvas as 8-bit RGB. The file appears complete or not at all (written as
// PATH.part, then renamed). Throws std::runtime_error naming the file on failure.
void write_png(const std::filesystem::path& path, const Canvas& canvas);

// Reads any PNG libpng understands (8 or 16 bit, grey, palette, RGB, alpha dropped) as 8-bit
// RGB, for tests and tools.
Canvas read_png(const std::filesystem::path& path);

}  // namespace grancyl::plot
