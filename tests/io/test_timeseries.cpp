// Time series: append and read back, fixed profile widths, resume without duplicate rows,
// a reader in another process while the writer runs (SWMR), and a writer that died.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

#include "grancyl/io/timeseries.hpp"
#include "h5_surgery.hpp"
#include "io_test_helpers.hpp"
#include "sample_data.hpp"

namespace grancyl {
namespace {

using io::FileFormatError;
using io::kEmptyBin;
using io::read_timeseries;
using io::TimeSeriesWriter;
using iotest::ScratchDir;
using iotest::synthetic_sample;

// Runs the probe on a file from a separate process; returns its output ("rows last-step").
std::string probe(const std::filesystem::path& file) {
  const std::string cmd = std::string(GRANCYL_TIMESERIES_PROBE) + " '" + file.string() + "' 2>&1";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = ::pclose(p);
  if (WEXITSTATUS(status) != 0) return "error: " + out;
  return out;
}

TEST(TimeSeries, RowsReadBackWithFixedProfileWidths) {
  ScratchDir dir;
  {
    TimeSeriesWriter w(dir / "ts.h5", 4, 3);
    for (int k = 0; k < 5; ++k) w.append(synthetic_sample(k, 5, k));  // axial too long
    EXPECT_EQ(w.rows(), 5u);
  }
  const auto ts = read_timeseries(dir / "ts.h5");
  ASSERT_EQ(ts.rows(), 5u);
  EXPECT_EQ(ts.axial_slices, 4);
  EXPECT_EQ(ts.radial_bins, 3);
  for (int k = 0; k < 5; ++k) {
    const Sample want = synthetic_sample(k, 5, k);
    const Sample got = ts.sample(static_cast<std::size_t>(k));
    EXPECT_EQ(got.step, want.step);
    EXPECT_EQ(got.time, want.time);
    EXPECT_EQ(got.revolutions, want.revolutions);
    EXPECT_EQ(got.s_a, want.s_a);
    EXPECT_EQ(got.s_r, want.s_r);
    EXPECT_EQ(got.kinetic_energy, want.kinetic_energy);
    EXPECT_EQ(got.bands, want.bands);
    EXPECT_EQ(got.particle_steps_per_second, want.particle_steps_per_second);
    ASSERT_EQ(got.axial_profile.size(), 4u);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(got.axial_profile[i], want.axial_profile[i]);
    ASSERT_EQ(got.radial_profile.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(got.radial_profile[i], i < k ? want.radial_profile[i] : kEmptyBin) << k << i;
    }
  }
}

io::ProfileGeometry geometry(double length, int slices, double depth) {
  io::ProfileGeometry g;
  g.drum_length = length;
  g.slice_width = length / slices;
  g.bin_depth = depth;
  return g;
}

TEST(TimeSeries, TheProfilesSayWhatTheirColumnsCover) {
  ScratchDir dir;
  {
    TimeSeriesWriter w(dir / "ts.h5", 5, 4, std::nullopt, geometry(12.0, 5, 0.75));
    w.append(synthetic_sample(0));
  }
  const auto ts = read_timeseries(dir / "ts.h5");
  EXPECT_EQ(ts.geometry.drum_length, 12.0);
  EXPECT_EQ(ts.geometry.slice_width, 2.4);
  EXPECT_EQ(ts.geometry.bin_depth, 0.75);
  // A file that does not say (an older build's) reads as not known.
  { TimeSeriesWriter w(dir / "old.h5", 5, 4); }
  EXPECT_TRUE(std::isnan(read_timeseries(dir / "old.h5").geometry.slice_width));
}

TEST(TimeSeries, AResumeKeepsTheFilesSlicesOrRefusesNamingTheKey) {
  // An output.axial_bin or radial_bin edited between two parts of a run: rows of the new
  // slicing appended to the old ones could not be told apart (they were once re-cut to the new
  // width, silently mixing two geometries in one dataset).
  ScratchDir dir;
  const auto file = dir / "ts.h5";
  const auto write = [&] {
    std::filesystem::remove(file);
    TimeSeriesWriter w(file, 5, 4, std::nullopt, geometry(12.0, 5, 1.0));
    for (int k = 0; k < 3; ++k) w.append(synthetic_sample(k));
  };
  const auto refused = [&](int slices, int bins, const io::ProfileGeometry& g,
                           const std::string& key) {
    write();
    try {
      TimeSeriesWriter w(file, slices, bins, std::int64_t{3000}, g);
      ADD_FAILURE() << "accepted " << slices << " x " << bins;
    } catch (const io::OutputMismatch& e) {
      EXPECT_EQ(e.key(), key);
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
    EXPECT_EQ(read_timeseries(file).rows(), 3u);  // the file is left as it was
  };
  refused(3, 4, geometry(12.0, 3, 1.0), "output.axial_bin");    // other widths
  refused(5, 4, geometry(12.5, 5, 1.0), "output.axial_bin");    // the same count, wider
  refused(5, 4, geometry(12.0, 5, 1.05), "output.radial_bin");  // ceil(D / h) unchanged
  refused(5, 6, geometry(12.0, 5, 1.0), "output.radial_bin");
  // A fresh start over an old attempt (no row kept) takes the new slices.
  write();
  {
    TimeSeriesWriter w(file, 3, 4, std::int64_t{-1}, geometry(12.0, 3, 1.0));
    EXPECT_EQ(w.rows(), 0u);
  }
  EXPECT_EQ(read_timeseries(file).axial_slices, 3);
  // The same geometry goes on.
  write();
  {
    TimeSeriesWriter w(file, 5, 4, std::int64_t{3000}, geometry(12.0, 5, 1.0));
    EXPECT_EQ(w.rows(), 3u);
  }
  // A file of an older build (no geometry) with the same widths goes on, and says it now.
  std::filesystem::remove(file);
  {
    TimeSeriesWriter w(file, 5, 4);
    w.append(synthetic_sample(0));
  }
  { TimeSeriesWriter w(file, 5, 4, std::int64_t{3000}, geometry(12.0, 5, 1.0)); }
  EXPECT_EQ(read_timeseries(file).geometry.slice_width, 2.4);
}

TEST(TimeSeries, ResumeDropsRowsAfterTheCheckpointStep) {
  ScratchDir dir;
  {
    TimeSeriesWriter w(dir / "ts.h5", 5, 4);
    for (int k = 0; k < 5; ++k) w.append(synthetic_sample(k));  // steps 1000..5000
  }
  {
    TimeSeriesWriter w(dir / "ts.h5", 5, 4, std::int64_t{3000});
    EXPECT_EQ(w.rows(), 3u);
    EXPECT_TRUE(w.recovery_note().empty());
    Sample s = synthetic_sample(3);
    s.s_a = 42;
    w.append(s);
  }
  auto ts = read_timeseries(dir / "ts.h5");
  ASSERT_EQ(ts.rows(), 4u);
  EXPECT_EQ(ts.step, (std::vector<std::int64_t>{1000, 2000, 3000, 4000}));
  EXPECT_EQ(ts.s_a[3], 42);
  EXPECT_EQ(ts.s_a[1], 0.1);

  // Resuming where there is no file yet just starts one.
  TimeSeriesWriter fresh(dir / "none.h5", 5, 4, std::int64_t{10});
  EXPECT_EQ(fresh.rows(), 0u);
}

TEST(TimeSeries, AnotherProcessReadsWhileTheRunWrites) {
  ScratchDir dir;
  TimeSeriesWriter w(dir / "live.h5", 5, 4);
  EXPECT_EQ(probe(dir / "live.h5"), "0 -1\n");
  for (int k = 0; k < 3; ++k) w.append(synthetic_sample(k));
  EXPECT_EQ(probe(dir / "live.h5"), "3 3000\n");
  for (int k = 3; k < 5; ++k) w.append(synthetic_sample(k));
  EXPECT_EQ(probe(dir / "live.h5"), "5 5000\n");
  w.close();
  EXPECT_EQ(probe(dir / "live.h5"), "5 5000\n");
}

TEST(TimeSeries, AWriterThatDiedLeavesAReadableAndResumableFile) {
  ScratchDir dir;
  const auto file = dir / "died.h5";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    TimeSeriesWriter* w = new TimeSeriesWriter(file, 5, 4);  // never closed
    for (int k = 0; k < 3; ++k) w->append(synthetic_sample(k));
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(read_timeseries(file).rows(), 3u);
  {
    TimeSeriesWriter w(file, 5, 4, std::int64_t{2000});
    EXPECT_EQ(w.rows(), 2u);
    w.append(synthetic_sample(2));
  }
  EXPECT_EQ(read_timeseries(file).rows(), 3u);
}

TEST(TimeSeries, DamagedFileIsSetAsideOnResume) {
  ScratchDir dir;
  {
    TimeSeriesWriter w(dir / "ts.h5", 5, 4);
    for (int k = 0; k < 50; ++k) w.append(synthetic_sample(k));
  }
  iotest::truncate_to(dir / "ts.h5", 0.4);
  EXPECT_THROW(read_timeseries(dir / "ts.h5"), FileFormatError);
  TimeSeriesWriter w(dir / "ts.h5", 5, 4, std::int64_t{3000});
  EXPECT_EQ(w.rows(), 0u);
  EXPECT_NE(w.recovery_note().find("ts.h5.damaged"), std::string::npos) << w.recovery_note();
  EXPECT_TRUE(std::filesystem::exists(dir / "ts.h5.damaged"));
  w.append(synthetic_sample(3));
  EXPECT_EQ(read_timeseries(dir / "ts.h5").rows(), 1u);
  // Damaged a second time: the first set-aside copy stays, the new one gets its own name.
  const auto first_copy = std::filesystem::file_size(dir / "ts.h5.damaged");
  w.close();
  iotest::truncate_to(dir / "ts.h5", 0.4);
  TimeSeriesWriter again(dir / "ts.h5", 5, 4, std::int64_t{3000});
  EXPECT_NE(again.recovery_note().find("ts.h5.damaged.2"), std::string::npos)
      << again.recovery_note();
  EXPECT_EQ(std::filesystem::file_size(dir / "ts.h5.damaged"), first_copy);
  EXPECT_TRUE(std::filesystem::exists(dir / "ts.h5.damaged.2"));
}

TEST(TimeSeries, DiskFullIsAWriteErrorAndTheRowsSoFarStayReadable) {
  ScratchDir dir;
  const iotest::TinyDisk disk(dir / "tiny", "200k");
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): " << disk.error();
  std::size_t written = 0;
  {
    TimeSeriesWriter w(dir / "tiny" / "ts.h5", 200, 200);
    try {
      for (int k = 0; k < 100000; ++k, ++written) w.append(synthetic_sample(k, 200, 200));
      FAIL() << "the disk never filled";
    } catch (const io::WriteError& e) {
      EXPECT_NE(std::string(e.what()).find("disk full"), std::string::npos) << e.what();
    }
  }
  EXPECT_GT(written, 10u);
  EXPECT_EQ(read_timeseries(dir / "tiny" / "ts.h5").rows(), written);
}

TEST(TimeSeries, CutAtAnyLengthIsAClearError) {
  ScratchDir dir;
  {
    TimeSeriesWriter w(dir / "ts.h5", 5, 4);
    for (int k = 0; k < 300; ++k) w.append(synthetic_sample(k));
  }
  const auto size = std::filesystem::file_size(dir / "ts.h5");
  for (std::uintmax_t cut = 0; cut < size; cut += std::max<std::uintmax_t>(size / 97, 1)) {
    std::filesystem::copy_file(dir / "ts.h5", dir / "cut.h5",
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(dir / "cut.h5", cut);
    EXPECT_THROW(read_timeseries(dir / "cut.h5"), FileFormatError) << cut;
  }
}

TEST(TimeSeries, ForeignOrMisshapenFilesAreClearErrors) {
  ScratchDir dir;
  iotest::write_text(dir / "text.h5", "hello");
  EXPECT_THROW(read_timeseries(dir / "text.h5"), FileFormatError);
  EXPECT_THROW(read_timeseries(dir / "absent.h5"), FileFormatError);
  {
    TimeSeriesWriter w(dir / "ts.h5", 5, 4);
    w.append(synthetic_sample(0));
  }
  iotest::reshape_dataset(dir / "ts.h5", "/profiles/axial", {1});
  try {
    read_timeseries(dir / "ts.h5");
    FAIL();
  } catch (const FileFormatError& e) {
    EXPECT_EQ(e.object(), "/profiles/axial");
  }
  {
    TimeSeriesWriter w(dir / "ts2.h5", 5, 4);
    w.append(synthetic_sample(0));
  }
  iotest::delete_link(dir / "ts2.h5", "/timeseries/s_r");
  try {
    read_timeseries(dir / "ts2.h5");
    FAIL();
  } catch (const FileFormatError& e) {
    EXPECT_EQ(e.object(), "/timeseries/s_r");
  }
}

}  // namespace
}  // namespace grancyl
