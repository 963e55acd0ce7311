// read_timeseries on arbitrary files: FileFormatError, never a crash, another exception or a
// hang.
#include <hdf5.h>

#include "fuzz_util.hpp"
#include "grancyl/io/timeseries.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] { return H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0; }();
  (void)quiet;
  const auto& file = grancyl::fuzz::input_file(data, size, ".h5");
  try {
    const grancyl::io::TimeSeries ts = grancyl::io::read_timeseries(file);
    for (std::size_t r = 0; r < ts.rows() && r < 3; ++r) (void)ts.sample(r);
  } catch (const grancyl::io::FileFormatError&) {
  }
  return 0;
}
