// Helpers shared by the fuzz targets.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>

namespace grancyl::fuzz {

// Writes the input to a file of this process (under $TMPDIR, else /dev/shm or /tmp) and
// returns its path; the readers under test take paths (HDF5 opens files itself).
const std::filesystem::path& input_file(const std::uint8_t* data, std::size_t size,
                                        const char* suffix);

}  // namespace grancyl::fuzz
