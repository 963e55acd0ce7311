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
  // Checkpoints: the whole file (HDF5's metadata included), whose contact count the estimate
  // can only guess (3 per grain with the tangential spring, about 2.8 in a turning bed; far
  // fewer in this short run): within a third.
  int checkpoints = 0;
  for (const auto& e : fs::directory_iterator(dir / "checkpoints")) {
    ++checkpoints;
    const auto size = static_cast<double>(fs::file_size(e.path()));
    EXPECT_NEAR(o.checkpoint_bytes / size, 1.0, 1.0 / 3) << e.path();
  }
  EXPECT_EQ(checkpoints, s.output.checkpoints_kept) << name;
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
