// Canvas <-> PNG file (8-bit RGB) through libpng.
#pragma once

#include <filesystem>

#include "grancyl/plot/canvas.hpp"

namespace grancyl::plot {

// Writes the canvas as 8-bit RGB. The file appears complete or not at all: it is written
// beside PATH under a name of its own (PATH.part.XXXXXX, so two writers do not share one) and
// renamed over it, keeping an old file's permissions (a symbolic link at PATH is replaced by
// the file). Throws std::runtime_error naming the file on failure.
void write_png(const std::filesystem::path& path, const Canvas& canvas);

// Reads any PNG libpng understands (8 or 16 bit, grey, palette, RGB, alpha dropped) as 8-bit
// RGB, for tests and tools.
Canvas read_png(const std::filesystem::path& path);

}  // namespace grancyl::plot
