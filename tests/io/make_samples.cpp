// Writes small files of known content for check_files.py (h5py, MDAnalysis, XDMF).
//   make_samples DIR         snap.h5md, subset.h5md, periodic.h5md, ts.h5
//   make_samples --hold DIR  ts-live.h5 in steps: 3 rows, wait for a line on stdin, 2 more,
//                            wait, close (a reader checks the file in between)
// Particle with id r has, in frame f: position (0.01 r + f, -0.02 r, 0.1 r + 0.5 f),
// velocity (r, f, -1), diameter 1 + 0.001 r, species r % 2; step 100 (f + 1), time 0.5 (f + 1).
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include "grancyl/io/h5md.hpp"
#include "grancyl/io/timeseries.hpp"

namespace {

using namespace grancyl;

Frame frame(int n, int f) {
  Frame fr;
  fr.step = 100 * (f + 1);
  fr.time = 0.5 * (f + 1);
  fr.revolutions = 0.25 * (f + 1);
  for (int k = 0; k < n; ++k) {
    const int r = (k * 7 + f * 3) % n;  // engine order differs from id order, and per frame
    fr.id.push_back(static_cast<std::uint32_t>(r));
    fr.x.push_back(static_cast<float>(0.01 * r + f));
    fr.y.push_back(static_cast<float>(-0.02 * r));
    fr.z.push_back(static_cast<float>(0.1 * r + 0.5 * f));
    fr.vx.push_back(static_cast<float>(r));
    fr.vy.push_back(static_cast<float>(f));
    fr.vz.push_back(-1.0f);
    fr.diameter.push_back(static_cast<float>(1 + 0.001 * r));
    fr.species.push_back(static_cast<std::uint8_t>(r % 2));
  }
  return fr;
}

Sample sample(int k) {
  Sample s;
  s.step = 1000 * (k + 1);
  s.time = 5.0 * (k + 1);
  s.revolutions = 0.5 * (k + 1);
  s.s_a = 0.1 * k;
  s.s_r = -0.05 * k;
  s.kinetic_energy = 1.5;
  s.bands = k + 1;
  s.particle_steps_per_second = 1e6;
  s.axial_profile.assign(5, 0.2 * k);
  s.radial_profile.assign(static_cast<std::size_t>(1 + k), 0.3);  // shorter than the width
  return s;
}

Scene scene(bool periodic) {
  Scene s = default_scene();
  s.drum.diameter = 14;
  s.drum.length = 12;
  s.drum.periodic = periodic;
  s.fill.b = 2.0;
  return s;
}

}  // namespace

int main(int argc, char** argv) try {
  using namespace grancyl::io;
  if (argc == 3 && std::string(argv[1]) == "--hold") {
    const std::filesystem::path dir = argv[2];
    std::filesystem::create_directories(dir);
    TimeSeriesWriter w(dir / "ts-live.h5", 5, 4);
    std::string line;
    for (int k = 0; k < 5; ++k) {
      w.append(sample(k));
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
    H5mdWriter w(dir / "snap.h5md", scene(false), o, "[drum]\ndiameter = 14.0\n");
    for (int f = 0; f < frames; ++f) w.write(frame(n, f));
  }
  {
    H5mdOptions o;
    o.selection = Selection::random_fraction(0.3, 11);
    o.velocities = false;
    H5mdWriter w(dir / "subset.h5md", scene(false), o);
    for (int f = 0; f < frames; ++f) w.write(frame(n, f));
    std::printf("subset %zu\n", w.selected_ids().size());
  }
  {
    H5mdWriter w(dir / "periodic.h5md", scene(true));
    w.write(frame(n, 0));
  }
  {
    TimeSeriesWriter w(dir / "ts.h5", 5, 4);
    for (int k = 0; k < 3; ++k) w.append(sample(k));
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "make_samples: %s\n", e.what());
  return 2;
}
