// H5mdReader on arbitrary files: FileFormatError, never a crash, another exception or a hang.
#include <hdf5.h>

#include <algorithm>

#include "fuzz_util.hpp"
#include "grancyl/io/h5md.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] { return H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0; }();
  (void)quiet;
  const auto& file = grancyl::fuzz::input_file(data, size, ".h5");
  namespace io = grancyl::io;
  try {
    io::H5mdReader reader(file);
    const io::SnapshotInfo& info = reader.info();
    const std::size_t n = std::min<std::size_t>(info.frames, 3);
    for (std::size_t i = 0; i < n; ++i) (void)reader.frame(i);
    if (info.frames > 0) (void)reader.frame(info.frames - 1);
  } catch (const io::FileFormatError&) {
  }
  return 0;
}
