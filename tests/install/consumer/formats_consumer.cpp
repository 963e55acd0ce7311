// A downstream reader of grancyl's files that links only grancyl::formats: writes one H5MD
// frame and reads it back.
#include <cstdio>
#include <filesystem>

#include "grancyl/io/h5md.hpp"

int main(int argc, char** argv) {
  const std::filesystem::path file =
      std::filesystem::path(argc > 1 ? argv[1] : ".") / "formats_consumer.h5";
  grancyl::Frame f;
  f.step = 7;
  f.id = {0, 1};
  f.x = {1, 2};
  f.y = {0, 0};
  f.z = {3, 4};
  f.vx = f.vy = f.vz = {0, 0};
  f.diameter = {1, 1.8f};
  f.species = {0, 1};
  {
    grancyl::io::H5mdWriter w(file, grancyl::io::SnapshotGeometry{10, 8, false, 1.8});
    w.write(f);
  }
  const grancyl::io::H5mdReader r(file);
  const auto back = r.frame(0);
  std::printf("formats_consumer: %zu frame(s), %zu particles, D = %g\n", r.info().frames,
              back.x.size(), r.info().drum_diameter);
  std::filesystem::remove(file);
  return r.info().frames == 1 && back.x.size() == 2 && back.z[1] == 4 &&
                 r.info().drum_diameter == 10
             ? 0
             : 1;
}
