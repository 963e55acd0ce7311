// Writes small files of known content for check_files.py (h5py, MDAnalysis, XDMF).
//   make_samples DIR         snap.h5md, subset.h5md, periodic.h5md, salvaged.h5md, ts.h5
//   make_samples --hold DIR  ts-live.h5 in steps: 3 rows, wait for a line on stdin, 2 more,
//                            wait, close (a reader checks the file in between)
// Frame and sample contents: sample_data.hpp.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>

#include "grancyl/io/h5md.hpp"
#include "grancyl/io/salvage.hpp"
#include "grancyl/io/timeseries.hpp"
#include "sample_data.hpp"

using grancyl::iotest::sample_scene;
using grancyl::iotest::synthetic_frame;
using grancyl::iotest::synthetic_sample;

int main(int argc, char** argv) try {
  using namespace grancyl::io;
  if (argc == 3 && std::string(argv[1]) == "--hold") {
    const std::filesystem::path dir = argv[2];
    std::filesystem::create_directories(dir);
    TimeSeriesWriter w(dir / "ts-live.h5", 5, 4);
    std::string line;
    for (int k = 0; k < 5; ++k) {
      w.append(synthetic_sample(k));
      if (k == 2 || k == 4) {
        std::cout << "ready " << (k + 1) << std::endl;
        std::getline(std::cin, line);
      }
    }
    w.close();
    return 0;
  }
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s [--hold] DIR\n", argv[0]);
    return 1;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  const int n = 50, frames = 4;
  {
    H5mdOptions o;
    o.deflate = 4;
    o.author = "make_samples";
    H5mdWriter w(dir / "snap.h5md", sample_scene(false), o, "[drum]\ndiameter = 14.0\n");
    for (int f = 0; f < frames; ++f) w.write(synthetic_frame(n, f));
  }
  {
    H5mdOptions o;
    o.selection = Selection::random_fraction(0.3, 11);
    o.velocities = false;
    H5mdWriter w(dir / "subset.h5md", sample_scene(false), o);
    for (int f = 0; f < frames; ++f) w.write(synthetic_frame(n, f));
    std::printf("subset %zu\n", w.selected_ids().size());
  }
  {
    H5mdWriter w(dir / "periodic.h5md", sample_scene(true));
    w.write(synthetic_frame(n, 0));
  }
  {
    // snap.h5md again, through salvage_snapshots and the resume that follows it (as after a
    // crash): the readers must take the copy as they take the original.
    H5mdOptions o;
    o.deflate = 4;
    o.author = "make_samples";
    {
      H5mdWriter w(dir / "salvaged.h5md", sample_scene(false), o, "[drum]\ndiameter = 14.0\n");
      for (int f = 0; f < frames; ++f) w.write(synthetic_frame(n, f));
    }
    const SalvageReport r = salvage_snapshots(dir / "salvaged.h5md");
    if (r.kept != static_cast<std::size_t>(frames)) throw std::runtime_error(r.describe("frame"));
    H5mdWriter::resume(dir / "salvaged.h5md", 1'000'000, sample_scene(false), o).close();
  }
  {
    TimeSeriesWriter w(dir / "ts.h5", 5, 4);
    for (int k = 0; k < 3; ++k) w.append(synthetic_sample(k));
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "make_samples: %s\n", e.what());
  return 2;
}
