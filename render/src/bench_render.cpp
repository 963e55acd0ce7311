// bench_render: time one frame of a Table I run #A sized system (D 40, L 240, 71,600 grains,
// half full, 12 bands) in every view at 1600x900, on one thread unless told otherwise.
//
//   bench_render [--threads N] [--repeat R] [--out DIR] [--size WxH] [FILE.h5md]
//
// With FILE, the last frame of that snapshot file is timed instead of the synthetic bed.
// With --out, the images are written there (view_ss<k>.png) to look at.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "grancyl/io/h5md.hpp"
#include "grancyl/plot/png_file.hpp"
#include "grancyl/render/renderer.hpp"
#include "grancyl/render/series.hpp"

namespace gr = grancyl::render;

namespace {

struct Bed {
  std::vector<double> x, y, z, d;
  std::vector<std::uint8_t> species;
};

// Lattice sites in the bore, lowest under a surface of slope 0.47 first, jittered; species by
// alternating axial bands.
Bed synthetic_bed(double D, double L, std::size_t n, int bands) {
  const double R = 0.5 * D, slope = 0.47, a = 1.28;
  struct Site {
    double x, y, z, h;
  };
  std::vector<Site> sites;
  for (double z = 0.6; z <= L - 0.6; z += a)
    for (double y = -R + 0.6; y <= R - 0.6; y += a)
      for (double x = -R + 0.6; x <= R - 0.6; x += a)
        if (x * x + y * y <= (R - 0.6) * (R - 0.6)) sites.push_back({x, y, z, y - slope * x});
  std::sort(sites.begin(), sites.end(), [](const Site& p, const Site& q) { return p.h < q.h; });
  if (sites.size() > n) sites.resize(n);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.12, 0.12), size(0.922, 1.122), u(0, 1);
  Bed b;
  for (const Site& s : sites) {
    b.x.push_back(s.x + jitter(rng));
    b.y.push_back(s.y + jitter(rng));
    b.z.push_back(s.z + jitter(rng));
    const int band = std::min(bands - 1, static_cast<int>(s.z / (L / bands)));
    const bool big = u(rng) < (band % 2 == 0 ? 0.45 : 0.03);
    b.species.push_back(big ? 1 : 0);
    b.d.push_back(size(rng) * (big ? 1.8 : 1.0));
  }
  return b;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 1, repeat = 3, width = 1600, height = 900;
  std::string out, file;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_render: %s needs a value\n", arg.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "-h" || arg == "--help") {
      std::printf(
          "usage: bench_render [--threads N] [--repeat R] [--out DIR] [--size WxH] [FILE.h5md]\n"
          "Times grancyl::render on a snapshot file (or a built-in bed) and prints the frame "
          "rate.\n");
      return 0;
    }
    if (arg == "--threads")
      threads = std::atoi(next().c_str());
    else if (arg == "--repeat")
      repeat = std::max(1, std::atoi(next().c_str()));
    else if (arg == "--out")
      out = next();
    else if (arg == "--size")
      std::sscanf(next().c_str(), "%dx%d", &width, &height);
    else if (!arg.empty() && arg[0] != '-')
      file = arg;
    else {
      std::fprintf(stderr,
                   "usage: bench_render [--threads N] [--repeat R] [--out DIR] "
                   "[--size WxH] [FILE.h5md]\n");
      return 2;
    }
  }

  Bed bed;
  gr::DrumGeometry drum{40.0, 240.0};
  grancyl::io::SnapshotFrame frame;
  gr::ParticleView view;
  if (file.empty()) {
    bed = synthetic_bed(drum.diameter, drum.length, 71600, 12);
    view.x = bed.x;
    view.y = bed.y;
    view.z = bed.z;
    view.diameter = bed.d;
    view.species = bed.species;
  } else {
    const grancyl::io::H5mdReader reader(file);
    drum = gr::drum_of(reader.info());
    frame = reader.frame(reader.info().frames - 1);
    view = gr::view_of(frame);
  }
  std::printf("bench_render: %zu particles, D %g, L %g, %dx%d, %d thread(s), best of %d\n",
              view.size(), drum.diameter, drum.length, width, height, threads, repeat);
  if (!out.empty()) std::filesystem::create_directories(out);

  struct Case {
    gr::View view;
    const char* name;
    double trim;
  };
  const Case cases[] = {{gr::View::kOblique, "oblique", 0},
                        {gr::View::kTop, "top", 0},
                        {gr::View::kAxial, "axial", 0.1},
                        {gr::View::kSlice, "slice", 0}};
  double worst_ss1 = 0;
  for (int ss : {1, 2}) {
    for (const Case& c : cases) {
      gr::RenderOptions o;
      o.view = c.view;
      o.width = width;
      o.height = height;
      o.supersample = ss;
      o.threads = threads;
      o.filters.end_trim = c.trim;
      o.slice_z = 0.5 * drum.length;
      o.slice_thickness = 0.03 * drum.length;
      o.legend_lines = {"BENCH " + std::string(c.name)};
      double best = 1e30;
      grancyl::plot::Canvas img(1, 1);
      for (int r = 0; r < repeat; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        img = gr::render(view, drum, o);
        best = std::min(best, seconds_since(t0));
      }
      if (ss == 1) worst_ss1 = std::max(worst_ss1, best);
      std::printf("  %-8s supersample %d: %8.1f ms\n", c.name, ss, 1e3 * best);
      if (!out.empty()) {
        const std::string f = out + "/" + c.name + "_ss" + std::to_string(ss) + ".png";
        const auto t0 = std::chrono::steady_clock::now();
        grancyl::plot::write_png(f, img);
        std::printf("           png write  : %8.1f ms  %s\n", 1e3 * seconds_since(t0), f.c_str());
      }
    }
  }
  std::printf("slowest view without supersampling: %.1f ms (target < 2000 ms)\n", 1e3 * worst_ss1);
  return 0;
}
