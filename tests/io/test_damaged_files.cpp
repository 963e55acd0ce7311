// Damage that the fuzzers found (docs/reliability.md, "Bad input"), rebuilt by hand: each must
// be a FileFormatError naming the dataset, never a heap overflow, an allocation the file's
// size cannot justify (std::bad_alloc, std::length_error) or a reader that never returns.
// The fuzzers' own reproducers are replayed by test_fuzz_corpus (tests/fuzz/corpus/*/found-*).
#include <signal.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>

#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/io/timeseries.hpp"
#include "h5_surgery.hpp"
#include "io_test_helpers.hpp"
#include "sample_data.hpp"

namespace grancyl {
namespace {

using io::FileFormatError;
using iotest::ScratchDir;

// Runs `body` in a child with an alarm of `seconds`: "" if it returned, else what happened
// (so that a hang fails the test instead of stalling it).
std::string in_child(const std::function<void()>& body, int seconds = 10) {
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::alarm(static_cast<unsigned>(seconds));
    try {
      body();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      std::_Exit(4);
    }
    std::_Exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return {};
  if (WIFSIGNALED(status))
    return WTERMSIG(status) == SIGALRM
               ? "no answer in " + std::to_string(seconds) + " s"
               : std::string("killed by signal ") + std::to_string(WTERMSIG(status));
  return "exit " + std::to_string(WEXITSTATUS(status));
}

// Replaces dataset `path` by an empty chunked one of `dims` (extendible first axis): the
// dataspace claims data the file never stored.
void replace_by_unwritten(const std::filesystem::path& file, const char* path,
                          std::vector<hsize_t> dims, hid_t type) {
  iotest::Rw f(file);
  ASSERT_GE(f.id(), 0);
  H5Ldelete(f.id(), path, H5P_DEFAULT);
  std::vector<hsize_t> max = dims, chunk = dims;
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (i == 0 || dims[i] == 0)
      max[i] = H5S_UNLIMITED;  // (a zero-length axis must be extendible to be chunked)
    chunk[i] = i == 0 ? 1 : std::max<hsize_t>(std::min<hsize_t>(dims[i], 1u << 16), 1);
  }
  hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max.data());
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  hid_t d = H5Dcreate2(f.id(), path, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(space);
}

template <class F>
std::string format_error_object(F&& f) {
  try {
    f();
  } catch (const FileFormatError& e) {
    return e.object();
  } catch (const std::exception& e) {
    return std::string("not a FileFormatError: ") + e.what();
  }
  return "no error";
}

TEST(DamagedFiles, CheckpointWithAHugeDataspaceIsAFormatError) {
  ScratchDir dir;
  const Scene scene = iotest::small_scene();
  io::write_checkpoint(dir / "ckpt.h5", iotest::random_state(50, 1, 1), scene, "");
  // 2^40 particles, stored nowhere: reading it used to ask for 8 TiB.
  replace_by_unwritten(dir / "ckpt.h5", "/particles/x", {hsize_t{1} << 40}, H5T_NATIVE_DOUBLE);
  EXPECT_EQ(format_error_object([&] { io::read_checkpoint_unchecked(dir / "ckpt.h5"); }),
            "/particles/x");
  // One array longer than the particle count: refused by its shape before it is read.
  io::write_checkpoint(dir / "b.h5", iotest::random_state(50, 1, 1), scene, "");
  replace_by_unwritten(dir / "b.h5", "/particles/vx", {hsize_t{1} << 40}, H5T_NATIVE_DOUBLE);
  EXPECT_EQ(format_error_object([&] { io::read_checkpoint_unchecked(dir / "b.h5"); }),
            "/particles/vx");
}

TEST(DamagedFiles, SnapshotWithHugeDataspacesIsAFormatError) {
  ScratchDir dir;
  {
    io::H5mdWriter w(dir / "s.h5", iotest::sample_scene());
    for (int f = 0; f < 2; ++f) w.write(iotest::synthetic_frame(40, f));
  }
  std::filesystem::copy_file(dir / "s.h5", dir / "frames.h5");
  // 2^32 frames of 40 particles: 2 TB of positions that are not in the file.
  replace_by_unwritten(dir / "frames.h5", "/particles/all/position/value",
                       {hsize_t{1} << 32, 40, 3}, H5T_NATIVE_FLOAT);
  EXPECT_EQ(format_error_object([&] { io::H5mdReader r(dir / "frames.h5"); }),
            "/particles/all/position/value");
  // The per-frame step array: 2^40 entries.
  std::filesystem::copy_file(dir / "s.h5", dir / "step.h5");
  replace_by_unwritten(dir / "step.h5", "/particles/all/position/step", {hsize_t{1} << 40},
                       H5T_NATIVE_INT64);
  EXPECT_EQ(format_error_object([&] { io::H5mdReader r(dir / "step.h5"); }),
            "/particles/all/position/step");
  // Zero particles, but 2^50 frames: empty rows must not make every per-frame array that long.
  std::filesystem::copy_file(dir / "s.h5", dir / "empty.h5");
  replace_by_unwritten(dir / "empty.h5", "/particles/all/position/value", {hsize_t{1} << 50, 0, 3},
                       H5T_NATIVE_FLOAT);
  EXPECT_EQ(format_error_object([&] { io::H5mdReader r(dir / "empty.h5"); }),
            "/particles/all/position/value");
  // Box edges whose dimensions multiply past 2^64: a wrapped element count would size the
  // buffer that HDF5 then fills (in a child: without the check this overruns the heap).
  std::filesystem::copy_file(dir / "s.h5", dir / "edges.h5");
  iotest::delete_link(dir / "edges.h5", "/particles/all/box/edges");
  replace_by_unwritten(dir / "edges.h5", "/particles/all/box/edges",
                       {(hsize_t{1} << 40) + 1, hsize_t{1} << 24}, H5T_NATIVE_DOUBLE);
  EXPECT_EQ(in_child([&] {
              const std::string o =
                  format_error_object([&] { io::H5mdReader r(dir / "edges.h5"); });
              if (o != "/particles/all/box/edges") throw std::runtime_error(o);
            }),
            "");
}

TEST(DamagedFiles, ChunkShorterThanItsShapeIsAFormatError) {
  // The fuzzer's heap overflow: a chunk stored with fewer bytes than its shape holds, behind a
  // filter that does not change sizes (the deflate entry of the pipeline was damaged away, so
  // only shuffle is left). HDF5 1.10 then copies a whole chunk out of the shorter buffer.
  ScratchDir dir;
  const int n = 40;
  {
    io::H5mdWriter w(dir / "s.h5", iotest::sample_scene());
    for (int f = 0; f < 2; ++f) w.write(iotest::synthetic_frame(n, f));
  }
  {
    iotest::Rw f(dir / "s.h5");
    ASSERT_GE(f.id(), 0);
    const char* path = "/particles/all/position/value";
    H5Ldelete(f.id(), path, H5P_DEFAULT);
    hsize_t dims[3] = {2, hsize_t(n), 3}, max[3] = {H5S_UNLIMITED, hsize_t(n), 3},
            chunk[3] = {1, hsize_t(n), 3};
    hid_t space = H5Screate_simple(3, dims, max);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 3, chunk);
    H5Pset_shuffle(dcpl);
    hid_t d = H5Dcreate2(f.id(), path, H5T_NATIVE_FLOAT, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    ASSERT_GE(d, 0);
    std::vector<float> whole(n * 3, 1.0f);
    hsize_t at0[3] = {0, 0, 0}, at1[3] = {1, 0, 0};
    ASSERT_GE(H5Dwrite_chunk(d, H5P_DEFAULT, 0, at0, whole.size() * sizeof(float), whole.data()),
              0);
    // Frame 1: 121 bytes where 480 belong.
    ASSERT_GE(H5Dwrite_chunk(d, H5P_DEFAULT, 0, at1, 121, whole.data()), 0);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(space);
  }
  io::H5mdReader r(dir / "s.h5");
  ASSERT_EQ(r.info().frames, 2u);
  EXPECT_EQ(r.frame(0).x.size(), static_cast<std::size_t>(n));  // the whole chunk reads
  try {
    (void)r.frame(1);
    ADD_FAILURE() << "frame 1 read from a 121-byte chunk";
  } catch (const FileFormatError& e) {
    EXPECT_EQ(e.object(), "/particles/all/position/value");
    EXPECT_NE(std::string(e.what()).find("121 bytes of 480"), std::string::npos) << e.what();
  }
}

TEST(DamagedFiles, TimeSeriesWithADamagedSuperblockAnswersAtOnce) {
  // A time series is read in SWMR mode, where HDF5 retries a metadata block whose checksum
  // fails, in case a writer was mid-flush; with its default of 100 tries and a doubling sleep
  // that never ended on a damaged file.
  ScratchDir dir;
  {
    io::TimeSeriesWriter w(dir / "ts.h5", 5, 4);
    for (int k = 0; k < 10; ++k) w.append(iotest::synthetic_sample(k));
  }
  std::filesystem::copy_file(dir / "ts.h5", dir / "sum.h5");
  iotest::flip_byte(dir / "sum.h5", 45);  // the superblock's checksum
  std::filesystem::copy_file(dir / "ts.h5", dir / "base.h5");
  iotest::flip_byte(dir / "base.h5", 12);  // its base address
  for (const char* name : {"sum.h5", "base.h5"}) {
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(in_child([&] {
                try {
                  (void)io::read_timeseries(dir / name);
                } catch (const FileFormatError&) {
                  return;
                }
                throw std::runtime_error("read a damaged file without an error");
              }),
              "")
        << name;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0)
        << name;
  }
  // The writer's resume (RunDriver reading timeseries.h5 after a restart) goes through the same
  // reader: it sets the file aside instead of waiting for it.
  EXPECT_EQ(in_child([&] {
              io::TimeSeriesWriter w(dir / "sum.h5", 5, 4, std::int64_t{5000});
              if (w.recovery_note().find("sum.h5.damaged") == std::string::npos)
                throw std::runtime_error("no recovery note: " + w.recovery_note());
            }),
            "");
  // The undamaged file still reads.
  EXPECT_EQ(io::read_timeseries(dir / "ts.h5").rows(), 10u);
}

}  // namespace
}  // namespace grancyl
