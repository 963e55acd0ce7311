// plot --file: a time-series file (grancyl/io/timeseries.hpp) and, for the surface profile,
// an H5MD snapshot file (grancyl/io/h5md.hpp).
#include "plot_file_source.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "exit_codes.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/io/timeseries.hpp"
#include "scene_geometry.hpp"

namespace grancyl::client {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kSurfaceFrames = 10;  // Fig. 15 averages ten configurations

// A run directory keeps scene.toml beside timeseries.h5; it gives the drum length and bins.
std::optional<SceneGeometry> geometry_beside(const fs::path& file) {
  const fs::path scene = file.parent_path() / "scene.toml";
  std::ifstream in(scene);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return scene_geometry(text.str());
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void add_surface(PlotData& d, const std::string& snapshot_file) {
  io::H5mdReader reader{fs::path(snapshot_file)};
  const io::SnapshotInfo& info = reader.info();
  if (info.frames == 0) return;
  std::vector<SurfaceProfile> profiles;
  const std::size_t first = info.frames > kSurfaceFrames ? info.frames - kSurfaceFrames : 0;
  for (std::size_t i = first; i < info.frames; ++i) {
    const io::SnapshotFrame f = reader.frame(i);
    if (f.species.size() != f.x.size()) continue;  // species are needed to tell big from small
    ConfigView v;
    v.x = f.x;
    v.y = f.y;
    v.z = f.z;
    v.diameter = f.diameter;
    v.species = f.species;
    v.drum_diameter = info.drum_diameter;
    v.drum_length = info.drum_length;
    if (info.b) v.b = *info.b;
    profiles.push_back(surface_profile(v));
  }
  if (profiles.empty()) return;
  d.surface = average_profiles(profiles);
  d.surface_frames = static_cast<int>(profiles.size());
}

}  // namespace

PlotData plot_data_from_file(const std::string& timeseries_file, const std::string& snapshot_file) {
  PlotData d;
  d.title = fs::path(timeseries_file).filename().string();
  io::TimeSeries ts;
  try {
    ts = io::read_timeseries(timeseries_file);
  } catch (const std::exception& e) {
    throw ClientError(ExitCode::kUsage,
                      std::string("cannot read ") + timeseries_file + ": " + e.what());
  }
  const fs::path parent = fs::path(timeseries_file).parent_path();
  if (!parent.empty() && parent.filename() != ".") d.title = parent.filename().string();
  if (std::isfinite(ts.geometry.drum_length) && std::isfinite(ts.geometry.bin_depth)) {
    // The file says what its columns cover (files of builds since 2026-12-22).
    d.drum_length = ts.geometry.drum_length;
    d.radial_bin = ts.geometry.bin_depth;
  } else if (const auto g = geometry_beside(timeseries_file)) {
    d.drum_length = g->drum_length;
    d.radial_bin = g->radial_bin;
  } else {
    // Without the scene, assume the default slice width and depth bin.
    d.drum_length = ts.axial_slices * SceneGeometry{}.axial_bin;
    d.radial_bin = SceneGeometry{}.radial_bin;
    std::fprintf(stderr, "note: no scene.toml beside %s; assuming %.2f-wide axial slices\n",
                 timeseries_file.c_str(), SceneGeometry{}.axial_bin);
  }
  const auto row = [](const std::vector<double>& all, std::size_t r, int width) {
    const auto w = static_cast<std::size_t>(std::max(width, 0));
    if (all.size() < (r + 1) * w) return std::vector<double>{};
    return std::vector<double>(all.begin() + static_cast<std::ptrdiff_t>(r * w),
                               all.begin() + static_cast<std::ptrdiff_t>((r + 1) * w));
  };
  for (std::size_t r = 0; r < ts.rows(); ++r)
    d.add_sample(ts.revolutions[r], ts.s_a[r], ts.s_r[r], row(ts.axial, r, ts.axial_slices),
                 row(ts.radial, r, ts.radial_bins));
  if (!snapshot_file.empty()) {
    try {
      add_surface(d, snapshot_file);
    } catch (const std::exception& e) {
      throw ClientError(ExitCode::kUsage,
                        std::string("cannot read ") + snapshot_file + ": " + e.what());
    }
    if (!d.surface)
      std::fprintf(stderr, "note: %s has no frames with species; surface profile skipped\n",
                   snapshot_file.c_str());
  }
  return d;
}

}  // namespace grancyl::client
