// What a run's files hold at its end (RunDriver writes them; docs/timeseries.md, docs/h5md.md,
// docs/checkpoint.md), for planning the disk of a long run (`grancyl validate`, the warnings of
// `grancyl run` and grancyld's SubmitRun): the counts are exact, the data sizes of the time
// series and snapshots too, the metadata and checkpoints estimates from measured files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "grancyl/scene.hpp"
#include "grancyl/scene_warnings.hpp"

namespace grancyl {

// Radial profile bins of the time series: ceil(D / output.radial_bin), at least 1.
int radial_bin_count(const Scene& scene);

struct OutputSizes {
  std::int64_t samples = 0;  // timeseries.h5 rows: one at t = 0, one per sample_interval
                             // (at most one a step), and one at the end when it falls
                             // between two
  std::int64_t snapshot_frames =
      0;                        // snapshots.h5 frames: samples 0, k, 2k, ... (k = snapshot_every)
  double timeseries_bytes = 0;  // the data of its datasets
  double snapshot_bytes = 0;    // the same, before compression (deflate 1 takes about a
                                // quarter off)
  double metadata_bytes = 0;    // HDF5's metadata of both and the XDMF sidecar, measured
  double checkpoint_bytes = 0;  // one checkpoint (its contact count varies: a guess)
  int checkpoints_kept = 0;     // on disk at the end: output.checkpoints_kept, or fewer
                                // when the run writes fewer
  // The run directory at the end: the files above and the checkpoints kept.
  double at_rest_bytes() const {
    return timeseries_bytes + snapshot_bytes + metadata_bytes + checkpoints_kept * checkpoint_bytes;
  }
  // The most on disk at once: one checkpoint more while the rotation writes a new one, and a
  // second time series while a resume rewrites it.
  double total_bytes() const { return at_rest_bytes() + checkpoint_bytes + timeseries_bytes; }
};

// For a run of `scene` from t = 0 to its planned revolutions with n grains.
OutputSizes estimate_output_sizes(const Scene& scene, std::int64_t n);

// A warning ("output: ...") when the files still to be written (the estimate less `written`,
// what the run's directory holds already) outgrow the space free on `dir`'s file system now: the
// run would pause on a full disk part-way. Nothing when they fit or the space is unknown.
std::optional<SceneWarning> disk_space_warning(const Scene& scene, std::int64_t n,
                                               const std::filesystem::path& dir,
                                               double written = 0);

// "4.1 MB", "1.23 GB": decimal units, three significant figures.
std::string byte_text(double bytes);

}  // namespace grancyl
