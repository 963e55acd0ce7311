#include "grancyl/run/output_sizes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <system_error>

#include "grancyl/observables.hpp"

namespace grancyl {

int radial_bin_count(const Scene& s) {
  return std::max(1, static_cast<int>(std::ceil(s.drum.diameter / s.output.radial_bin)));
}

OutputSizes estimate_output_sizes(const Scene& scene, std::int64_t n) {
  OutputSizes o;
  const auto& out = scene.output;
  // RunDriver samples at t = 0 and at each multiple of the interval, at most once a step; a
  // plan that ends between two gets one more at its end. In doubles, capped: a scene may ask
  // for more samples than an int64 counts.
  const double intervals = std::ceil(scene.revolutions / out.sample_interval - 1e-9);
  const double steps =
      std::ceil(scene.revolutions * 2 * std::numbers::pi / std::abs(scene.drum.omega * scene.dt));
  const double samples = 1 + std::min(intervals, steps);
  o.samples = static_cast<std::int64_t>(std::min(samples, 9e18));
  // Frames at samples 0, k, 2k, ...: ceil(samples / k).
  if (out.snapshot_every > 0)
    o.snapshot_frames = (o.samples + out.snapshot_every - 1) / out.snapshot_every;
  const double grains = static_cast<double>(std::max<std::int64_t>(n, 0));
  const auto rows = static_cast<double>(o.samples), frames = static_cast<double>(o.snapshot_frames);
  // Per row: step (int64), six doubles (time, revolutions, S_a, S_r, kinetic energy,
  // throughput), bands (int32), then the axial and radial profiles as doubles.
  const int profile = axial_slice_count(scene.drum.length, out.axial_bin) + radial_bin_count(scene);
  o.timeseries_bytes = rows * (8 + 6 * 8 + 4 + 8.0 * profile);
  if (o.snapshot_frames > 0) {
    // Per frame and grain: position and velocity (float x 3 each), species (uint8), diameter
    // (float), id (int32); per frame: step, time, box edges (3 x 3 doubles), revolutions. Once:
    // the selected ids and the sidecar's connectivity (int32 each).
    o.snapshot_bytes = frames * (33 * grains + 16 + 72 + 8) + 8 * grains;
  }
  // Measured: about 16 kB of HDF5 metadata in a time series; per snapshot frame about 4 kB (its
  // chunks' index entries and the five row views of the XDMF sidecar) and 1.4 kB of sidecar.
  o.metadata_bytes = 16e3 + (o.snapshot_frames > 0 ? 4e3 + frames * 5.4e3 : 0);
  // A checkpoint (docs/checkpoint.md, measured): about 80 kB of HDF5 metadata, 200 bytes per
  // grain, and 32 per stored contact. Pair contacts are stored with the tangential spring
  // between grains (a turning bed holds 2 to 4 per grain); a wall lined with grains stores its
  // contacts too when the wall has its spring (about 3 for each grain touching it, some
  // pi D L / 2 of them: half the wall under the bed). The image wall's slips are per grain.
  const auto& f = scene.force;
  const bool pair_history = f.tangential_spring && f.k_g > 0;
  const bool wall_history = f.tangential_spring && f.wall_friction && f.k_g_wall > 0;
  double contacts = pair_history ? 3 * grains : 0;
  if (scene.drum.wall == WallKind::kGrains && wall_history)
    contacts +=
        3 * std::min(grains, std::numbers::pi * scene.drum.diameter * scene.drum.length / 2);
  o.checkpoint_bytes = 80e3 + 200 * grains + 32 * contacts;
  // One at each checkpoint interval and one at the end; the rotation keeps the newest few.
  const double written = std::floor(scene.revolutions / out.checkpoint_interval + 1e-9) + 1;
  o.checkpoints_kept = static_cast<int>(std::min<double>(out.checkpoints_kept, written));
  return o;
}

std::optional<SceneWarning> disk_space_warning(const Scene& scene, std::int64_t n,
                                               const std::filesystem::path& dir, double written) {
  const double total = estimate_output_sizes(scene, n).total_bytes();
  std::error_code ec;
  const auto space = std::filesystem::space(dir, ec);
  const auto free = static_cast<double>(space.available);
  if (ec || free >= total - written) return std::nullopt;
  return SceneWarning{"output", "the run's files need about " + byte_text(total) +
                                    " by its end (grancyl validate lists them), " +
                                    (written > 0 ? byte_text(written) + " written so far; " : "") +
                                    "the disk of " + dir.string() + " has " + byte_text(free) +
                                    " free: the run pauses when it is full"};
}

std::string byte_text(double bytes) {
  constexpr std::array<const char*, 5> units{"B", "kB", "MB", "GB", "TB"};
  std::size_t u = 0;
  while (bytes >= 999.5 && u + 1 < units.size()) {
    bytes /= 1000;
    ++u;
  }
  char buf[32];
  // Whole numbers of bytes, and of terabytes past 999 (where %g would switch to exponents).
  const char* format = u == 0 || bytes >= 999.5 ? "%.0f %s" : bytes < 9.995 ? "%.2f %s" : "%.3g %s";
  std::snprintf(buf, sizeof buf, format, bytes, units[u]);
  return buf;
}

}  // namespace grancyl
