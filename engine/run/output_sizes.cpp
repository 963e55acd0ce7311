#include "grancyl/run/output_sizes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <system_error>

#include "grancyl/observables.hpp"

namespace grancyl {

int radial_bin_count(const Scene& s) {
  return std::max(1, static_cast<int>(std::ceil(s.drum.diameter / s.output.radial_bin)));
}

OutputSizes estimate_output_sizes(const Scene& scene, std::int64_t n) {
  OutputSizes o;
  const auto& out = scene.output;
  // RunDriver samples at t = 0 and at each multiple of the interval; a plan that ends between
  // two gets one more at its end.
  const double intervals = scene.revolutions / out.sample_interval;
  o.samples = 1 + static_cast<std::int64_t>(std::ceil(intervals - 1e-9));
  if (out.snapshot_every > 0) o.snapshot_frames = o.samples / out.snapshot_every;
  const double grains = static_cast<double>(std::max<std::int64_t>(n, 0));
  // Per row: step (int64), six doubles (time, revolutions, S_a, S_r, kinetic energy,
  // throughput), bands (int32), then the axial and radial profiles as doubles.
  const int profile = axial_slice_count(scene.drum.length, out.axial_bin) + radial_bin_count(scene);
  o.timeseries_bytes = static_cast<double>(o.samples) * (8 + 6 * 8 + 4 + 8.0 * profile);
  if (o.snapshot_frames > 0) {
    // Per frame and grain: position and velocity (float x 3 each), species (uint8), diameter
    // (float), id (int32); per frame: step, time, box edges (3 x 3 doubles), revolutions. Once:
    // the selected ids and the sidecar's connectivity (int32 each).
    o.snapshot_bytes =
        static_cast<double>(o.snapshot_frames) * (33 * grains + 16 + 72 + 8) + 8 * grains;
  }
  // docs/checkpoint.md: about 200 bytes per grain and 32 per stored contact, and about 96 kB of
  // HDF5 metadata for its datasets; contacts are kept only with the tangential spring (k_g or
  // k_g_wall > 0): a turning bed has about 2.8 per grain.
  const bool history = scene.force.k_g > 0 || scene.force.k_g_wall > 0;
  o.checkpoint_bytes = 96e3 + grains * (200 + (history ? 3 * 32 : 0));
  o.checkpoints_kept = out.checkpoints_kept;
  return o;
}

std::optional<SceneWarning> disk_space_warning(const Scene& scene, std::int64_t n,
                                               const std::filesystem::path& dir, double written) {
  const double total = estimate_output_sizes(scene, n).total_bytes();
  std::error_code ec;
  const auto space = std::filesystem::space(dir, ec);
  const auto free = static_cast<double>(space.available);
  if (ec || free >= total - written) return std::nullopt;
  return SceneWarning{"output", "the run's files take up to " + byte_text(total) +
                                    " at its end (grancyl validate lists them), " +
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
