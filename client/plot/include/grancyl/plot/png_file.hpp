// Canvas <-> PNG file (8-bit RGB) through libpng.
#pragma once

#include <filesystem>

#include "grancyl/plot/canvas.hpp"

namespace grancyl::plot {

// Writes the canvas; throws std::runtime_error with libpng's message on failure.
void write_png(const std::filesystem::path& path, const Canvas& canvas);

// Reads any PNG libpng understands, converted to 8-bit RGB (for tests and tools).
Canvas read_png(const std::filesystem::path& path);

}  // namespace grancyl::plot
