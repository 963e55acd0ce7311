// `plot --file`: the plots' lengths come from the time series' own geometry, then from a
// scene.toml beside it, then the defaults.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "grancyl/io/timeseries.hpp"
#include "plot_file_source.hpp"

namespace grancyl::client {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("grancyl-plot-file-" + name + "-" + std::to_string(std::random_device{}()));
  fs::create_directories(d);
  return d;
}

void write_series(const fs::path& file, const io::ProfileGeometry& g) {
  io::TimeSeriesWriter w(file, 5, 4, std::nullopt, g);
  Sample s;
  s.axial_profile.assign(5, 0.5);
  s.radial_profile.assign(4, 0.5);
  for (int k = 0; k < 3; ++k) {
    s.step = 100 * k;
    s.revolutions = 0.5 * k;
    w.append(s);
  }
}

TEST(ClientPlotFile, LengthsComeFromTheFilesOwnGeometryFirst) {
  const fs::path dir = fresh_dir("geometry");
  io::ProfileGeometry g;
  g.drum_length = 12.0;
  g.slice_width = 2.4;
  g.bin_depth = 0.75;
  write_series(dir / "timeseries.h5", g);
  // A scene beside it that says otherwise (an edited copy): the file's own geometry wins.
  std::ofstream(dir / "scene.toml") << "[drum]\nlength = 50.0\n[output]\nradial_bin = 2.0\n";
  PlotData d = plot_data_from_file((dir / "timeseries.h5").string(), "");
  EXPECT_EQ(d.drum_length, 12.0);
  EXPECT_EQ(d.radial_bin, 0.75);
  // A file that does not say (an older build's): the scene beside it ...
  fs::remove(dir / "timeseries.h5");
  write_series(dir / "timeseries.h5", io::ProfileGeometry{});
  d = plot_data_from_file((dir / "timeseries.h5").string(), "");
  EXPECT_EQ(d.drum_length, 50.0);
  EXPECT_EQ(d.radial_bin, 2.0);
  // ... else the default slice width and depth bin.
  fs::remove(dir / "scene.toml");
  d = plot_data_from_file((dir / "timeseries.h5").string(), "");
  EXPECT_EQ(d.drum_length, 5 * 2.5);
  EXPECT_EQ(d.radial_bin, 1.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace grancyl::client
