// Reads a time series from a separate process (the SWMR test runs it while writing).
// Prints "<rows> <last step>"; exit status 2 with the error message on failure.
#include <cstdio>
#include <exception>

#include "grancyl/io/timeseries.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s FILE\n", argv[0]);
    return 1;
  }
  try {
    const auto ts = grancyl::io::read_timeseries(argv[1]);
    std::printf("%zu %lld\n", ts.rows(), ts.rows() ? static_cast<long long>(ts.step.back()) : -1LL);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
