// Salvage of damaged outputs (io/salvage.hpp): the frames and rows that still read are copied
// into a new file at the old name, the damaged file is kept beside it, and a resume appends to
// the copy.
#include <fcntl.h>
#include <hdf5.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "grancyl/io/h5md.hpp"
#include "grancyl/io/salvage.hpp"
#include "grancyl/io/timeseries.hpp"
#include "h5_surgery.hpp"
#include "io_test_helpers.hpp"
#include "sample_data.hpp"

namespace grancyl {
namespace {

using io::H5mdOptions;
using io::H5mdWriter;
using iotest::sample_scene;
using iotest::ScratchDir;
using iotest::synthetic_frame;

constexpr int kN = 51;  // coprime to 7, as synthetic_frame wants

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<char> bytes(const std::filesystem::path& p) {
  const std::string s = slurp(p);
  return {s.begin(), s.end()};
}

int deflate_level(const std::filesystem::path& p, const char* dataset) {
  hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  hid_t plist = H5Dget_create_plist(d);
  unsigned flags = 0, level = 0;
  std::size_t n = 1;
  const herr_t found =
      H5Pget_filter_by_id2(plist, H5Z_FILTER_DEFLATE, &flags, &n, &level, 0, nullptr, nullptr);
  H5Pclose(plist);
  H5Dclose(d);
  H5Fclose(f);
  return found < 0 ? 0 : static_cast<int>(level);
}

void expect_same_frame(const io::SnapshotFrame& got, const io::SnapshotFrame& want, int k) {
  EXPECT_EQ(got.step, want.step) << "frame " << k;
  EXPECT_EQ(got.time, want.time) << "frame " << k;
  if (!(std::isnan(got.revolutions) && std::isnan(want.revolutions))) {
    EXPECT_EQ(got.revolutions, want.revolutions) << "frame " << k;
  }
  EXPECT_EQ(got.id, want.id) << "frame " << k;
  EXPECT_EQ(got.x, want.x) << "frame " << k;
  EXPECT_EQ(got.y, want.y) << "frame " << k;
  EXPECT_EQ(got.z, want.z) << "frame " << k;
  EXPECT_EQ(got.vx, want.vx) << "frame " << k;
  EXPECT_EQ(got.vy, want.vy) << "frame " << k;
  EXPECT_EQ(got.vz, want.vz) << "frame " << k;
  EXPECT_EQ(got.species, want.species) << "frame " << k;
  EXPECT_EQ(got.diameter, want.diameter) << "frame " << k;
}

// Five compressed frames of a strided selection, then frame 3's positions made unreadable
// (a flipped byte in the zlib header of its chunk: one chunk per frame).
struct DamagedAtFrame3 {
  ScratchDir dir;
  std::filesystem::path file = dir / "s.h5md";
  io::SnapshotFile original;
  std::vector<char> damaged_bytes;

  DamagedAtFrame3() {
    {
      H5mdOptions o;
      o.deflate = 2;
      o.selection = io::Selection::strided_fraction(0.5);
      o.author = "A. Researcher";
      H5mdWriter w(file, sample_scene(), o, "name = \"salvage\"\n");
      for (int f = 0; f < 5; ++f) w.write(synthetic_frame(kN, f));
    }
    original = io::read_h5md(file);
    iotest::flip_byte(file, iotest::chunk_address(file, "/particles/all/position/value", 3));
    damaged_bytes = bytes(file);
  }
};

TEST(Salvage, SnapshotFramesBeforeADamagedOneGoIntoANewFile) {
  DamagedAtFrame3 d;
  EXPECT_THROW(io::read_h5md(d.file), io::FileFormatError);  // the damage is real
  const io::SalvageReport r = io::salvage_snapshots(d.file);
  EXPECT_EQ(r.found, 5u);
  EXPECT_EQ(r.kept, 3u);
  EXPECT_NE(r.stopped.find("frame 3"), std::string::npos) << r.stopped;
  EXPECT_EQ(r.original, "s.h5md");
  EXPECT_EQ(r.aside, d.dir / "s.h5md.damaged");
  EXPECT_FALSE(std::filesystem::exists(d.dir / "s.h5md.salvage.tmp"));
  EXPECT_EQ(bytes(r.aside), d.damaged_bytes);  // kept as it was
  const std::string text = r.describe("frame");
  EXPECT_NE(text.find("moved to s.h5md.damaged"), std::string::npos) << text;
  EXPECT_NE(text.find("the first 3 frames of 5 copied into a new s.h5md"), std::string::npos)
      << text;

  const io::SnapshotFile copy = io::read_h5md(d.file);
  EXPECT_EQ(copy.info.selection, d.original.info.selection);
  EXPECT_EQ(copy.info.selection, "strided fraction 0.5 (every 2nd id)");
  EXPECT_EQ(copy.info.author, "A. Researcher");
  EXPECT_EQ(copy.info.scene_toml, "name = \"salvage\"\n");
  EXPECT_EQ(copy.info.particles, d.original.info.particles);
  EXPECT_EQ(copy.info.drum_diameter, 14);
  EXPECT_EQ(copy.info.drum_length, 12);
  ASSERT_TRUE(copy.info.b);
  EXPECT_EQ(*copy.info.b, 2.0);
  EXPECT_EQ(deflate_level(d.file, "/particles/all/position/value"), 2);
  EXPECT_EQ(copy.info.creator, d.original.info.creator);
  ASSERT_EQ(copy.frames.size(), 3u);
  for (int k = 0; k < 3; ++k)
    expect_same_frame(copy.frames[static_cast<std::size_t>(k)],
                      d.original.frames[static_cast<std::size_t>(k)], k);

  // A resume appends to the copy as to any file, with the sidecar for all its frames.
  {
    H5mdWriter w = H5mdWriter::resume(d.file, 100000, sample_scene());
    EXPECT_EQ(w.frames(), 3u);
    EXPECT_TRUE(w.recovery_note().empty()) << w.recovery_note();
    w.write(synthetic_frame(kN, 5));
  }
  const io::SnapshotFile resumed = io::read_h5md(d.file);
  ASSERT_EQ(resumed.frames.size(), 4u);
  EXPECT_EQ(resumed.frames[3].step, 600);
  EXPECT_EQ(resumed.frames[3].id, d.original.frames[0].id);  // the same particle rows
  const std::string sidecar = slurp(d.dir / "s.h5md.xmf");
  EXPECT_NE(sidecar.find("frame 3"), std::string::npos) << sidecar;
}

TEST(Salvage, ResumeCopiesTheFramesOfAFileItCannotReopen) {
  // The box edges in a shape the writer refuses: a stand-in for the damage a killed writer
  // left in a run (an XDMF link that would not delete, docs/reliability.md) that the in-place
  // reopen cannot get past while every frame still reads.
  ScratchDir dir;
  const auto file = dir / "s.h5md";
  {
    H5mdWriter w(file, sample_scene());
    for (int f = 0; f < 4; ++f) w.write(synthetic_frame(kN, f));
  }
  const io::SnapshotFile original = io::read_h5md(file);
  iotest::reshape_dataset(file, "/particles/all/box/edges/value", {4, 2});
  {
    // Resumed from the checkpoint at step 300: the fourth frame (step 400) is dropped.
    H5mdWriter w = H5mdWriter::resume(file, 300, sample_scene());
    EXPECT_EQ(w.frames(), 3u);
    const std::string note = w.recovery_note();
    EXPECT_NE(note.find("box/edges/value"), std::string::npos) << note;
    EXPECT_NE(note.find("moved to s.h5md.damaged; its 4 frames copied into a new s.h5md"),
              std::string::npos)
        << note;
    w.write(synthetic_frame(kN, 3, 350));
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "s.h5md.damaged"));
  const io::SnapshotFile resumed = io::read_h5md(file);
  ASSERT_EQ(resumed.frames.size(), 4u);
  for (int k = 0; k < 3; ++k)
    expect_same_frame(resumed.frames[static_cast<std::size_t>(k)],
                      original.frames[static_cast<std::size_t>(k)], k);
  EXPECT_EQ(resumed.frames[3].step, 350);
  EXPECT_EQ(resumed.info.selection, "all");
  EXPECT_NE(slurp(dir / "s.h5md.xmf").find("frame 3"), std::string::npos);
}

TEST(Salvage, ACrashBetweenTheLinkAndTheRenameIsTakenUpWhereItStopped) {
  // The damaged file already linked as s.h5md.damaged and the copy not yet renamed over it:
  // the next salvage keeps that name rather than linking the same file as .damaged.2.
  DamagedAtFrame3 d;
  std::filesystem::create_hard_link(d.file, d.dir / "s.h5md.damaged");
  const io::SalvageReport r = io::salvage_snapshots(d.file);
  EXPECT_EQ(r.aside, d.dir / "s.h5md.damaged");
  EXPECT_FALSE(std::filesystem::exists(d.dir / "s.h5md.damaged.2"));
  EXPECT_EQ(bytes(r.aside), d.damaged_bytes);
  EXPECT_EQ(io::read_h5md(d.file).frames.size(), 3u);
  // A dangling link takes a name too: the next damaged copy goes past it.
  std::filesystem::create_symlink(d.dir / "gone", d.dir / "s.h5md.damaged.2");
  iotest::truncate_to(d.file, 0.5);
  const io::SalvageReport again = io::salvage_snapshots(d.file);
  EXPECT_EQ(again.aside, d.dir / "s.h5md.damaged.3");
}

TEST(Salvage, AnUnreadableSnapshotFileIsOnlyMovedAside) {
  ScratchDir dir;
  const auto file = dir / "s.h5md";
  {
    H5mdWriter w(file, sample_scene());
    for (int f = 0; f < 3; ++f) w.write(synthetic_frame(kN, f));
  }
  iotest::truncate_to(file, 0.5);
  const io::SalvageReport r = io::salvage_snapshots(file);
  EXPECT_EQ(r.kept, 0u);
  EXPECT_EQ(r.found, 0u);
  EXPECT_FALSE(std::filesystem::exists(file));
  EXPECT_FALSE(std::filesystem::exists(dir / "s.h5md.salvage"));
  EXPECT_TRUE(std::filesystem::exists(dir / "s.h5md.damaged"));
  const std::string text = r.describe("frame");
  EXPECT_NE(text.find("nothing in it could be read back"), std::string::npos) << text;
}

TEST(Salvage, AFrameKilledPartWayIsLeftOutAndMissingElementsStayMissing) {
  // No velocities and no /observables/revolutions (an older file), and a writer killed after
  // it had appended the step and the positions of a fourth frame.
  ScratchDir dir;
  const auto file = dir / "s.h5md";
  {
    H5mdOptions o;
    o.velocities = false;
    H5mdWriter w(file, sample_scene(), o);
    for (int f = 0; f < 3; ++f) w.write(synthetic_frame(kN, f));
  }
  iotest::delete_link(file, "/observables");
  const io::SnapshotFile original = io::read_h5md(file);
  iotest::extend_rows(file, "/particles/all/position/step", 1);
  iotest::extend_rows(file, "/particles/all/position/value", 1);
  const io::SalvageReport r = io::salvage_snapshots(file);
  EXPECT_EQ(r.found, 3u);
  EXPECT_EQ(r.kept, 3u);
  const io::SnapshotFile copy = io::read_h5md(file);
  ASSERT_EQ(copy.frames.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const auto& f = copy.frames[static_cast<std::size_t>(k)];
    expect_same_frame(f, original.frames[static_cast<std::size_t>(k)], k);
    EXPECT_TRUE(f.vx.empty());
    EXPECT_TRUE(std::isnan(f.revolutions));
  }
}

TEST(Salvage, AFileHeldOpenElsewhereIsLeftAlone) {
  const char* locking = std::getenv("HDF5_USE_FILE_LOCKING");
  if (locking && std::string(locking) == "FALSE") GTEST_SKIP() << "HDF5 file locking is off";
  ScratchDir dir;
  const auto file = dir / "s.h5md";
  {
    H5mdWriter w(file, sample_scene());
    w.write(synthetic_frame(kN, 0));
  }
  const std::vector<char> before = bytes(file);
  // A lock on another open file description stands for a writer in another process.
  const int fd = ::open(file.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  EXPECT_THROW(io::salvage_snapshots(file), io::FileUnavailable);
  ::close(fd);
  EXPECT_EQ(bytes(file), before);
  EXPECT_FALSE(std::filesystem::exists(dir / "s.h5md.damaged"));
}

TEST(Salvage, NoRoomForTheCopyOnlyMovesTheFileAside) {
  // The copy's name taken by a directory that cannot be removed stands for a copy that cannot
  // be written (a full disk).
  DamagedAtFrame3 d;
  std::filesystem::create_directories(d.dir / "s.h5md.salvage.tmp" / "busy");
  const io::SalvageReport r = io::salvage_snapshots(d.file);
  EXPECT_EQ(r.kept, 0u);
  EXPECT_NE(r.stopped.find("the copy failed"), std::string::npos) << r.stopped;
  EXPECT_FALSE(std::filesystem::exists(d.file));
  EXPECT_EQ(bytes(r.aside), d.damaged_bytes);
  // The resume that follows starts a new file.
  H5mdWriter w = H5mdWriter::resume(d.file, 1000, sample_scene());
  EXPECT_EQ(w.frames(), 0u);
}

// Runs `write` (an endless appender) in a child process and kills it with SIGKILL after a
// pseudo-random wait from `seed`: longer while the file is still empty (`empty`: the child's
// start takes a few ms, more on a loaded machine), then any moment. True if the kill ended it.
template <class Write>
bool killed_while_writing(Write write, unsigned& seed, bool empty) {
  const pid_t child = ::fork();
  if (child < 0) return false;
  if (child == 0) {
    try {
      write();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "writer: %s\n", e.what());
    }
    ::_exit(3);  // only a failed open or write ends the loop
  }
  seed = seed * 1103515245u + 12345u;
  const int floor_us = empty ? 100000 : 2000;
  std::this_thread::sleep_for(std::chrono::microseconds(floor_us + (seed >> 8) % 30000));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  return WIFSIGNALED(status);
}

TEST(Salvage, AWriterKilledAtRandomAlwaysLeavesFramesThatResumeInOrder) {
  // A child process appends frames (deflated, 1,999 grains: a few ms each) until it is killed
  // with SIGKILL at a random moment, over and over; after every kill a resume must open the
  // file (in place, or through a salvage) and every frame it keeps must be whole and exact.
  ScratchDir dir;
  const auto file = dir / "s.h5md";
  constexpr int kGrains = 1999;  // coprime to 7
  const auto frame_of = [](std::int64_t step) {
    return synthetic_frame(kGrains, static_cast<int>(step / 100 - 1), step);
  };
  unsigned seed = 12345;
  int repaired = 0;
  std::size_t previous = 0;                                       // frames after the last resume
  const char* rounds_env = std::getenv("GRANCYL_SALVAGE_KILLS");  // more by hand
  const int rounds = rounds_env ? std::atoi(rounds_env) : 40;
  for (int round = 0; round < rounds; ++round) {
    const auto append_frames = [&] {
      H5mdOptions o;
      o.deflate = 1;
      H5mdWriter w =
          H5mdWriter::resume(file, std::numeric_limits<std::int64_t>::max(), sample_scene(), o);
      for (std::int64_t step = 100 * static_cast<std::int64_t>(w.frames() + 1);; step += 100)
        w.write(frame_of(step));
    };
    ASSERT_TRUE(killed_while_writing(append_frames, seed, previous == 0))
        << "round " << round << ": the writer stopped by itself";
    H5mdOptions o;
    o.deflate = 1;
    std::size_t frames = 0;
    {
      H5mdWriter w =
          H5mdWriter::resume(file, std::numeric_limits<std::int64_t>::max(), sample_scene(), o);
      frames = w.frames();
      if (!w.recovery_note().empty()) {
        ++repaired;
        if (rounds_env) std::printf("%s\n", w.recovery_note().c_str());
      }
    }
    if (frames == 0) continue;  // killed before its first frame (a file with none is not read)
    const io::SnapshotFile got = io::read_h5md(file);
    ASSERT_EQ(got.frames.size(), frames) << "round " << round;
    for (std::size_t k = 0; k < got.frames.size(); ++k) {
      const auto& f = got.frames[k];
      ASSERT_EQ(f.step, 100 * static_cast<std::int64_t>(k + 1)) << "round " << round;
      const Frame want = frame_of(f.step);
      // Rows are in id order; frame k's id r has x = 0.01 r + k (synthetic_frame).
      ASSERT_EQ(f.time, want.time) << "round " << round << " frame " << k;
      for (std::size_t r = 0; r < f.id.size(); r += 97) {
        ASSERT_EQ(f.x[r], static_cast<float>(0.01 * f.id[r] + static_cast<double>(k)))
            << "round " << round << " frame " << k;
        ASSERT_EQ(f.vx[r], static_cast<float>(f.id[r])) << "round " << round << " frame " << k;
      }
      ASSERT_EQ(f.id.size(), want.id.size());
    }
    // The child only appended: a kill tears at most the frames it was writing, so nothing that
    // a resume had kept before is lost.
    EXPECT_GE(frames, previous) << "round " << round << ": " << previous << " -> " << frames;
    previous = frames;
  }
  std::printf("random kills: %zu frames kept after %d kills; %d resumes repaired the file\n",
              previous, rounds, repaired);
  EXPECT_GT(previous, 0u);
}

TEST(Salvage, ATimeSeriesWriterKilledAtRandomAlwaysLeavesRowsThatResumeInOrder) {
  // As above for the time series (SWMR, rewritten at each resume): after every SIGKILL the
  // resume keeps whole rows in order, their values exact, and never fewer than the resume
  // before had kept.
  ScratchDir dir;
  const auto file = dir / "ts.h5";
  unsigned seed = 54321;
  std::size_t previous = 0;
  const char* rounds_env = std::getenv("GRANCYL_SALVAGE_KILLS");
  const int rounds = rounds_env ? std::atoi(rounds_env) : 40;
  for (int round = 0; round < rounds; ++round) {
    const auto append_rows = [&] {
      io::TimeSeriesWriter w(file, 40, 30, std::numeric_limits<std::int64_t>::max());
      for (int k = static_cast<int>(w.rows());; ++k) w.append(iotest::synthetic_sample(k, 40, 30));
    };
    ASSERT_TRUE(killed_while_writing(append_rows, seed, previous == 0))
        << "round " << round << ": the writer stopped by itself";
    std::size_t rows = 0;
    {
      io::TimeSeriesWriter w(file, 40, 30, std::numeric_limits<std::int64_t>::max());
      rows = w.rows();
      if (rounds_env && !w.recovery_note().empty()) std::printf("%s\n", w.recovery_note().c_str());
    }
    const io::TimeSeries got = io::read_timeseries(file);
    ASSERT_EQ(got.rows(), rows) << "round " << round;
    for (std::size_t r = 0; r < rows; ++r) {
      const Sample want = iotest::synthetic_sample(static_cast<int>(r), 40, 30);
      ASSERT_EQ(got.step[r], want.step) << "round " << round << " row " << r;
      ASSERT_EQ(got.s_r[r], want.s_r) << "round " << round << " row " << r;
      ASSERT_EQ(got.bands[r], want.bands) << "round " << round << " row " << r;
      ASSERT_EQ(got.axial[r * 40 + 39], want.axial_profile[39])
          << "round " << round << " row " << r;
      ASSERT_EQ(got.radial[r * 30 + 29], want.radial_profile[29])
          << "round " << round << " row " << r;
    }
    EXPECT_GE(rows, previous) << "round " << round << ": " << previous << " -> " << rows;
    previous = rows;
  }
  std::printf("random kills: %zu rows kept after %d kills\n", previous, rounds);
  EXPECT_GT(previous, 0u);
}

TEST(Salvage, TimeSeriesRowsGoIntoANewFileAndAResumeAppends) {
  ScratchDir dir;
  const auto file = dir / "ts.h5";
  {
    io::TimeSeriesWriter w(file, 5, 4);
    for (int k = 0; k < 7; ++k) w.append(iotest::synthetic_sample(k));
  }
  const io::TimeSeries original = io::read_timeseries(file);
  const std::vector<char> before = bytes(file);
  const io::SalvageReport r = io::salvage_timeseries(file);
  EXPECT_EQ(r.kept, 7u);
  EXPECT_EQ(r.found, 7u);
  EXPECT_EQ(bytes(r.aside), before);
  EXPECT_NE(r.describe("row").find("its 7 rows copied into a new ts.h5"), std::string::npos)
      << r.describe("row");
  const io::TimeSeries copy = io::read_timeseries(file);
  EXPECT_EQ(copy.axial_slices, 5);
  EXPECT_EQ(copy.radial_bins, 4);
  EXPECT_EQ(copy.step, original.step);
  EXPECT_EQ(copy.time, original.time);
  EXPECT_EQ(copy.revolutions, original.revolutions);
  EXPECT_EQ(copy.s_a, original.s_a);
  EXPECT_EQ(copy.s_r, original.s_r);
  EXPECT_EQ(copy.kinetic_energy, original.kinetic_energy);
  EXPECT_EQ(copy.particle_steps_per_second, original.particle_steps_per_second);
  EXPECT_EQ(copy.bands, original.bands);
  EXPECT_EQ(copy.axial, original.axial);
  EXPECT_EQ(copy.radial, original.radial);
  {
    io::TimeSeriesWriter w(file, 5, 4, original.step.back());
    EXPECT_EQ(w.rows(), 7u);
    EXPECT_TRUE(w.recovery_note().empty()) << w.recovery_note();
    w.append(iotest::synthetic_sample(7));
  }
  EXPECT_EQ(io::read_timeseries(file).rows(), 8u);

  // Unreadable: only moved aside, under the next free name.
  iotest::truncate_to(file, 0.4);
  const io::SalvageReport lost = io::salvage_timeseries(file);
  EXPECT_EQ(lost.kept, 0u);
  EXPECT_EQ(lost.aside, dir / "ts.h5.damaged.2");
  EXPECT_FALSE(std::filesystem::exists(file));
}

}  // namespace
}  // namespace grancyl
