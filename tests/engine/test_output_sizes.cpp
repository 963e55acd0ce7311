// The output-size estimate (grancyl/run/output_sizes.hpp) against the files a RunDriver run
// leaves: sample and frame counts exactly, the time series' and snapshots' data bytes exactly
// (summed over their numeric datasets with HDF5's own shapes and type sizes), a checkpoint
// within the spread of its contact count.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <set>
#include <string>

#include "grancyl/fill.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/io/timeseries.hpp"
#include "grancyl/run/output_sizes.hpp"
#include "grancyl/run/run_driver.hpp"

namespace grancyl {
namespace {

namespace fs = std::filesystem;

// Bytes of data in the file's numeric datasets, each object once (hard links share one),
// virtual ones (the XDMF sidecar's row views) and strings left out.
double numeric_bytes(const fs::path& file) {
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  double total = 0;
  const auto visit = [](hid_t root, const char* name, const H5O_info_t* info, void* data) {
    if (info->type != H5O_TYPE_DATASET) return 0;
    hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
    hid_t plist = H5Dget_create_plist(d);
    hid_t type = H5Dget_type(d);
    hid_t space = H5Dget_space(d);
    if (H5Pget_layout(plist) != H5D_VIRTUAL && H5Tget_class(type) != H5T_STRING)
      *static_cast<double*>(data) +=
          static_cast<double>(H5Sget_simple_extent_npoints(space)) * H5Tget_size(type);
    H5Sclose(space);
    H5Tclose(type);
    H5Pclose(plist);
    H5Dclose(d);
    return 0;
  };
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, visit, &total, H5O_INFO_BASIC);
  H5Fclose(f);
  return total;
}

Scene small_drum() {
  Scene s = default_scene();
  s.drum.diameter = 10;
  s.drum.length = 8;
  s.drum.omega = 0.5;
  s.fill.n = 160;
  s.output.sample_interval = 0.1;
  s.output.checkpoint_interval = 0.25;
  s.output.snapshot_every = 3;
  s.output.checkpoints_kept = 2;
  s.threads = 1;
  return s;
}

void expect_estimate_matches_run(const Scene& s, const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("grancyl-test-sizes-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    RunDriver d(s, dir);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const OutputSizes o = estimate_output_sizes(s, derive(s).n);
  EXPECT_EQ(o.samples, static_cast<std::int64_t>(io::read_timeseries(dir / "timeseries.h5").rows()))
      << name;
  EXPECT_EQ(o.timeseries_bytes, numeric_bytes(dir / "timeseries.h5")) << name;
  if (s.output.snapshot_every > 0) {
    EXPECT_EQ(o.snapshot_frames,
              static_cast<std::int64_t>(io::H5mdReader(dir / "snapshots.h5").info().frames))
        << name;
    EXPECT_EQ(o.snapshot_bytes, numeric_bytes(dir / "snapshots.h5")) << name;
  }
  int checkpoints = 0;
  double at_rest = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "events.log" &&
        e.path().filename() != "scene.toml") {
      at_rest += static_cast<double>(e.file_size());
      if (e.path().parent_path().filename() == "checkpoints") ++checkpoints;
    }
  EXPECT_EQ(checkpoints, o.checkpoints_kept) << name;
  // The whole directory, HDF5's metadata and the sidecar included, and the checkpoints whose
  // contact count the estimate guesses: within a quarter.
  EXPECT_NEAR(o.at_rest_bytes() / at_rest, 1.0, 0.25) << name << ": " << at_rest << " bytes";
  fs::remove_all(dir);
}

TEST(OutputSizes, CountsAndBytesAreThoseOfARunOnTheSampleGrid) {
  Scene s = small_drum();
  s.revolutions = 1.2;  // 13 samples, 4 snapshot frames
  expect_estimate_matches_run(s, "grid");
}

TEST(OutputSizes, APlanEndingBetweenSamplesHasOneMoreAtItsEnd) {
  Scene s = small_drum();
  s.revolutions = 0.95;
  s.output.axial_bin = 2.0;
  s.output.radial_bin = 0.75;
  s.force.k_g = 0;  // no contacts stored
  s.force.k_g_wall = 0;
  expect_estimate_matches_run(s, "offgrid");
  EXPECT_EQ(estimate_output_sizes(s, 160).samples, 11);  // 0, 0.1, ..., 0.9, then 0.95
}

// The newest checkpoint of a short run of the quick scene with n grains.
double checkpoint_size(std::int64_t n, bool spring, const std::string& name) {
  Scene s = default_scene();
  s.drum.diameter = 20;
  s.drum.length = 24;
  s.drum.omega = 0.2;
  s.fill.n = n;
  s.revolutions = 0.05;
  s.force.k_g = spring ? 500 : 0;
  s.force.k_g_wall = spring ? 500 : 0;
  s.threads = 1;
  const fs::path dir =
      fs::temp_directory_path() / ("grancyl-test-ckpt-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    RunDriver d(s, dir);
    EXPECT_EQ(d.run(), RunOutcome::kFinished);
  }
  double newest = 0;
  std::string newest_name;
  for (const auto& e : fs::directory_iterator(dir / "checkpoints"))
    if (e.path().filename().string() > newest_name) {
      newest_name = e.path().filename().string();
      newest = static_cast<double>(e.file_size());
    }
  fs::remove_all(dir);
  const double estimate = estimate_output_sizes(s, n).checkpoint_bytes;
  EXPECT_NEAR(estimate / newest, 1.0, 0.2) << name << ": " << newest << " bytes";
  return newest;
}

TEST(OutputSizes, ACheckpointGrowsByThePerGrainBytes) {
  // Without the spring no contacts are stored: what a grain adds is its state alone, 200
  // bytes by the estimate; the rest is HDF5's metadata, 80 kB by it. Both within a tenth.
  const double small = checkpoint_size(1300, false, "1300"),
               big = checkpoint_size(2600, false, "2600");
  const double per_grain = (big - small) / 1300;
  EXPECT_NEAR(per_grain / 200, 1.0, 0.1) << per_grain;
  EXPECT_NEAR((small - 1300 * per_grain) / 80e3, 1.0, 0.1) << small - 1300 * per_grain;
  // With it, the contacts add 2 to 4 of 32 bytes each a grain.
  const double contacts = (checkpoint_size(2600, true, "2600-spring") - big) / 2600 / 32;
  EXPECT_GT(contacts, 1.0);
  EXPECT_LT(contacts, 5.0);
}

TEST(OutputSizes, HugeRunsAreCountedWithoutOverflowAtOneSampleAStepAtMost) {
  Scene s = small_drum();
  s.revolutions = 1e300;
  const OutputSizes huge = estimate_output_sizes(s, 160);
  EXPECT_GT(huge.samples, std::int64_t{1} << 62);
  EXPECT_GT(huge.total_bytes(), 1e20);
  // A sample interval shorter than a step: one sample a step (252 steps for 0.1 revolutions
  // at 2,513.3 a revolution), as a real run takes them.
  s.revolutions = 0.1;
  s.output.sample_interval = 1e-6;
  s.output.snapshot_every = 0;
  EXPECT_EQ(estimate_output_sizes(s, 160).samples, 1 + 252);
  expect_estimate_matches_run(s, "every-step");
}

TEST(OutputSizes, ByteTextHasThreeFigures) {
  EXPECT_EQ(byte_text(0), "0 B");
  EXPECT_EQ(byte_text(999), "999 B");
  EXPECT_EQ(byte_text(4096), "4.10 kB");
  EXPECT_EQ(byte_text(45.6e6), "45.6 MB");
  EXPECT_EQ(byte_text(182.4e6), "182 MB");
  EXPECT_EQ(byte_text(1.234e9), "1.23 GB");
  EXPECT_EQ(byte_text(3e15), "3000 TB");
}

}  // namespace
}  // namespace grancyl
