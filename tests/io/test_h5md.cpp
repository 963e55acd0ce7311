// H5MD snapshots: round trip through the reader, selections, resume, the XDMF sidecar and
// damaged files. (The layout as other programs see it is checked by check_files.py.)
#include <fcntl.h>
#include <hdf5.h>
#include <pwd.h>
#include <sys/file.h>
#include <unistd.h>

#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/engine_frame.hpp"
#include "grancyl/io/h5md.hpp"
#include "h5_surgery.hpp"
#include "io_test_helpers.hpp"
#include "sample_data.hpp"

namespace grancyl {
namespace {

using io::FileFormatError;
using io::H5mdOptions;
using io::H5mdReader;
using io::H5mdWriter;
using io::Selection;
using iotest::sample_scene;
using iotest::ScratchDir;
using iotest::synthetic_frame;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::uint32_t> selected(const Selection& sel, const Frame& f) {
  return sel.resolve(f);
}

TEST(H5md, FramesReadBackInIdOrder) {
  ScratchDir dir;
  const int n = 51, frames = 3;
  {
    H5mdOptions o;
    o.deflate = 3;
    H5mdWriter w(dir / "s.h5md", sample_scene(), o, "name = \"x\"\n");
    for (int f = 0; f < frames; ++f) w.write(synthetic_frame(n, f));
    EXPECT_EQ(w.frames(), 3u);
    EXPECT_EQ(w.selected_ids().size(), static_cast<std::size_t>(n));
  }
  const auto file = io::read_h5md(dir / "s.h5md");
  EXPECT_EQ(file.info.group, "all");
  EXPECT_EQ(file.info.frames, 3u);
  EXPECT_EQ(file.info.particles, static_cast<std::size_t>(n));
  EXPECT_EQ(file.info.drum_diameter, 14);
  EXPECT_EQ(file.info.drum_length, 12);
  EXPECT_FALSE(file.info.periodic);
  ASSERT_TRUE(file.info.b);
  EXPECT_EQ(*file.info.b, 2.0);
  EXPECT_EQ(file.info.selection, "all");
  EXPECT_EQ(file.info.scene_toml, "name = \"x\"\n");
  EXPECT_EQ(file.info.creator, "grancyl " + std::string(io::version()));
  // Without options.author the author is the account running the writer: its passwd entry's
  // full name (GECOS up to the first comma; H5MD asks for a real name), else its login name,
  // else $USER (a container's uid may have no entry).
  const passwd* me = getpwuid(geteuid());
  const char* user = std::getenv("USER");
  std::string want = user && *user ? user : "grancyl";
  if (me) {
    const std::string gecos = me->pw_gecos ? me->pw_gecos : "";
    want = gecos.empty() || gecos[0] == ',' ? me->pw_name : gecos.substr(0, gecos.find(','));
  }
  EXPECT_EQ(file.info.author, want);
  for (int f = 0; f < frames; ++f) {
    const auto& fr = file.frames[static_cast<std::size_t>(f)];
    EXPECT_EQ(fr.step, 100 * (f + 1));
    EXPECT_EQ(fr.time, 0.5 * (f + 1));
    EXPECT_EQ(fr.revolutions, 0.25 * (f + 1));
    for (int r = 0; r < n; ++r) {
      const auto k = static_cast<std::size_t>(r);
      ASSERT_EQ(fr.id[k], static_cast<std::uint32_t>(r));
      EXPECT_EQ(fr.x[k], static_cast<float>(0.01 * r + f));
      EXPECT_EQ(fr.y[k], static_cast<float>(-0.02 * r));
      EXPECT_EQ(fr.z[k], static_cast<float>(0.1 * r + 0.5 * f));
      EXPECT_EQ(fr.vx[k], r);
      EXPECT_EQ(fr.vy[k], f);
      EXPECT_EQ(fr.vz[k], -1);
      EXPECT_EQ(fr.diameter[k], static_cast<float>(1 + 0.001 * r));
      EXPECT_EQ(fr.species[k], r % 2);
    }
  }
}

TEST(H5md, AuthorIsWrittenAsGiven) {
  ScratchDir dir;
  H5mdOptions o;
  o.author = "Dennis C. Rapaport \u00e9 \"quoted\"";
  {
    H5mdWriter w(dir / "a.h5md", sample_scene(), o);
    w.write(synthetic_frame(5, 0));
  }
  EXPECT_EQ(io::read_h5md(dir / "a.h5md").info.author, o.author);
}

TEST(H5md, PeriodicDrumAndNoVelocities) {
  ScratchDir dir;
  H5mdOptions o;
  o.velocities = false;
  {
    H5mdWriter w(dir / "p.h5md", sample_scene(true), o);
    w.write(synthetic_frame(11, 0));
  }
  H5mdReader r(dir / "p.h5md");
  EXPECT_TRUE(r.info().periodic);
  EXPECT_TRUE(r.frame(0).vx.empty());
  EXPECT_THROW(r.frame(1), FileFormatError);
}

TEST(H5md, AFileClosedBeforeItsFirstFrameHasNoBoxWithoutEdges) {
  // H5MD lets a box leave out edges only if no boundary is periodic; a run cancelled before its
  // first snapshot must not leave such a box (MDAnalysis and the spec both refuse it).
  ScratchDir dir;
  { H5mdWriter w(dir / "empty.h5md", sample_scene(true), H5mdOptions{}); }
  const auto exists = [&](const char* path) {
    const hid_t f = H5Fopen((dir / "empty.h5md").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    EXPECT_GE(f, 0);
    // Link by link: H5Lexists wants every group above the last link to exist.
    bool yes = true;
    const std::string p = path;
    for (std::size_t at = p.find('/', 1); yes; at = p.find('/', at + 1)) {
      yes = H5Lexists(f, p.substr(0, at).c_str(), H5P_DEFAULT) > 0;
      if (at == std::string::npos) break;
    }
    H5Fclose(f);
    return yes;
  };
  EXPECT_TRUE(exists("/h5md"));
  EXPECT_FALSE(exists("/particles/all/box"));
  EXPECT_THROW(H5mdReader r(dir / "empty.h5md"), FileFormatError);
  // The first frame brings the box, with its edges and the periodic boundary.
  {
    H5mdWriter w = H5mdWriter::resume(dir / "empty.h5md", 0, sample_scene(true), H5mdOptions{});
    w.write(synthetic_frame(11, 0));
  }
  EXPECT_TRUE(exists("/particles/all/box/edges/value"));
  EXPECT_TRUE(H5mdReader(dir / "empty.h5md").info().periodic);
}

TEST(H5md, FractionsAreStableAcrossRunsAndSizes) {
  const Frame small = synthetic_frame(1003, 0), big = synthetic_frame(2003, 0);
  const auto a = selected(Selection::random_fraction(0.3, 5), small);
  EXPECT_GT(a.size(), 250u);
  EXPECT_LT(a.size(), 350u);
  EXPECT_EQ(a, selected(Selection::random_fraction(0.3, 5), small));
  EXPECT_NE(a, selected(Selection::random_fraction(0.3, 6), small));
  // The same ids are taken whatever N: a particle's fate depends on its id and the seed only.
  std::vector<std::uint32_t> b;
  for (std::uint32_t id : selected(Selection::random_fraction(0.3, 5), big)) {
    if (id < 1003) b.push_back(id);
  }
  EXPECT_EQ(a, b);

  const auto s = selected(Selection::strided_fraction(0.1), small);
  EXPECT_EQ(s.size(), 101u);
  for (std::uint32_t id : s) EXPECT_EQ(id % 10, 0u);
  EXPECT_EQ(selected(Selection::all(), small).size(), 1003u);
}

TEST(H5md, SpeciesSlabsAndIdLists) {
  const Frame f = synthetic_frame(101, 0);  // z = 0.1 id, r = |(0.01, -0.02)| id
  for (std::uint32_t id : selected(Selection::of_species(1), f)) EXPECT_EQ(id % 2, 1u);
  EXPECT_EQ(selected(Selection::of_species(1), f).size(), 50u);
  const auto z = selected(Selection::axial_slab(2.05, 3.05), f);
  EXPECT_EQ(z, (std::vector<std::uint32_t>{21, 22, 23, 24, 25, 26, 27, 28, 29, 30}));
  const auto r = selected(Selection::radial_slab(0.0, 0.0224 * 10.5), f);
  EXPECT_EQ(r.size(), 11u);  // ids 0..10: r = 0.02236 id
  EXPECT_EQ(selected(Selection::id_list({7, 3, 3, 99}), f), (std::vector<std::uint32_t>{3, 7, 99}));
  EXPECT_THROW(selected(Selection::id_list({5, 1000}), f), std::invalid_argument);
  EXPECT_THROW(selected(Selection::axial_slab(50, 60), f), std::invalid_argument);
  EXPECT_NE(Selection::axial_slab(2, 3).describe().find("first frame"), std::string::npos);
  EXPECT_EQ(Selection::strided_fraction(0.5).describe(), "strided fraction 0.5 (every 2nd id)");
  EXPECT_TRUE(Selection::strided_fraction(1.0 / 3).describe().ends_with("(every 3rd id)"));
  EXPECT_EQ(Selection::strided_fraction(0.01).describe(), "strided fraction 0.01 (every 100th id)");
  EXPECT_TRUE(Selection::strided_fraction(1.0 / 21).describe().ends_with("(every 21st id)"));
  EXPECT_TRUE(Selection::strided_fraction(1.0 / 12).describe().ends_with("(every 12th id)"));
  EXPECT_EQ(Selection::strided_fraction(1).describe(), "strided fraction 1 (every id)");
}

TEST(H5md, SlabIsResolvedAtTheFirstFrameAndFollowed) {
  ScratchDir dir;
  H5mdOptions o;
  o.selection = Selection::axial_slab(1.0, 2.0);
  {
    H5mdWriter w(dir / "slab.h5md", sample_scene(), o);
    for (int f = 0; f < 4; ++f) w.write(synthetic_frame(101, f));  // z moves by 0.5 a frame
  }
  const auto file = io::read_h5md(dir / "slab.h5md");
  EXPECT_EQ(file.info.particles, 11u);  // ids 10..20 at the first frame
  EXPECT_NE(file.info.selection.find("axial slab"), std::string::npos);
  for (const auto& fr : file.frames) {
    EXPECT_EQ(fr.id.front(), 10u);
    EXPECT_EQ(fr.id.back(), 20u);
  }
  EXPECT_FLOAT_EQ(file.frames[3].z[0], 1.0f + 1.5f);
}

TEST(H5md, BadFramesAreRefused) {
  ScratchDir dir;
  H5mdWriter w(dir / "s.h5md", sample_scene());
  w.write(synthetic_frame(11, 0));
  EXPECT_THROW(w.write(synthetic_frame(11, 1, 100)), std::invalid_argument);  // same step
  EXPECT_THROW(w.write(synthetic_frame(10, 1)), std::invalid_argument);       // id 10 gone
  Frame f = synthetic_frame(11, 1);
  f.diameter.pop_back();
  EXPECT_THROW(w.write(f), std::invalid_argument);
  w.write(synthetic_frame(11, 2));
  EXPECT_EQ(w.frames(), 2u);
}

TEST(H5md, ResumeDropsLaterFramesAndKeepsTheSelection) {
  ScratchDir dir;
  H5mdOptions o;
  o.selection = Selection::random_fraction(0.5, 3);
  std::vector<std::uint32_t> ids;
  {
    H5mdWriter w(dir / "r.h5md", sample_scene(), o);
    for (int f = 0; f < 4; ++f) w.write(synthetic_frame(101, f));  // steps 100..400
    ids = w.selected_ids();
  }
  {
    H5mdWriter w = H5mdWriter::resume(dir / "r.h5md", 250, sample_scene());
    EXPECT_EQ(w.frames(), 2u);
    EXPECT_EQ(w.selected_ids(), ids);
    w.write(synthetic_frame(101, 3, 300));
  }
  const auto file = io::read_h5md(dir / "r.h5md");
  ASSERT_EQ(file.frames.size(), 3u);
  EXPECT_EQ(file.frames[2].step, 300);
  EXPECT_FLOAT_EQ(file.frames[2].x[0], static_cast<float>(0.01 * ids[0] + 3));
  EXPECT_EQ(file.frames[2].id, ids);
  EXPECT_NE(slurp(dir / "r.h5md.xmf").find("frame 2"), std::string::npos);
  EXPECT_EQ(slurp(dir / "r.h5md.xmf").find("frame 3"), std::string::npos);

  // Nothing there yet: resume creates the file.
  H5mdWriter fresh = H5mdWriter::resume(dir / "new.h5md", 1000, sample_scene());
  fresh.write(synthetic_frame(11, 0));
  EXPECT_EQ(fresh.frames(), 1u);
}

TEST(H5md, AFreshStartReplacesAnEarlierAttemptsFile) {
  // `grancyl run` into a directory an earlier attempt (another scene, no checkpoint) wrote to:
  // the file once kept that attempt's particle set, box and parameters.
  ScratchDir dir;
  {
    H5mdWriter w(dir / "s.h5md", sample_scene(), H5mdOptions{}, "name = \"old\"\n");
    for (int f = 0; f < 3; ++f) w.write(synthetic_frame(101, f));
  }
  Scene other = sample_scene();
  other.drum.diameter = 20;
  other.drum.length = 9;
  {
    H5mdWriter w = H5mdWriter::resume(dir / "s.h5md", -1, other, H5mdOptions{}, "name = \"new\"\n");
    EXPECT_EQ(w.frames(), 0u);
    EXPECT_FALSE(std::filesystem::exists(dir / "s.h5md.xmf"));  // the old frames' sidecar
    w.write(synthetic_frame(51, 0, 0));
    EXPECT_TRUE(w.recovery_note().empty());
  }
  const auto file = io::read_h5md(dir / "s.h5md");
  ASSERT_EQ(file.frames.size(), 1u);
  EXPECT_EQ(file.info.particles, 51u);
  EXPECT_DOUBLE_EQ(file.info.drum_diameter, 20);
  EXPECT_DOUBLE_EQ(file.info.drum_length, 9);
  EXPECT_EQ(file.info.scene_toml, "name = \"new\"\n");
}

TEST(H5md, ResumeRecordsTheSceneAsResumed) {
  // An edited output setting (axial_bin) or a steered Omega: analyze takes the file's scene.
  ScratchDir dir;
  {
    H5mdWriter w(dir / "s.h5md", sample_scene(), H5mdOptions{}, "axial_bin = 2.5\n");
    for (int f = 0; f < 2; ++f) w.write(synthetic_frame(101, f));
  }
  {
    H5mdWriter w = H5mdWriter::resume(dir / "s.h5md", 1000, sample_scene(), H5mdOptions{},
                                      "axial_bin = 2.0\n");
    EXPECT_EQ(w.frames(), 2u);
    w.write(synthetic_frame(101, 2));
  }
  const auto file = io::read_h5md(dir / "s.h5md");
  EXPECT_EQ(file.frames.size(), 3u);
  EXPECT_EQ(file.info.scene_toml, "axial_bin = 2.0\n");
}

TEST(H5md, ResumeSetsADamagedFileAsideAndStartsANewOne) {
  ScratchDir dir;
  {
    H5mdWriter w(dir / "s.h5md", sample_scene());
    for (int f = 0; f < 3; ++f) w.write(synthetic_frame(101, f));
  }
  const auto size = std::filesystem::file_size(dir / "s.h5md");
  iotest::truncate_to(dir / "s.h5md", 0.5);
  {
    H5mdWriter w = H5mdWriter::resume(dir / "s.h5md", 1000, sample_scene());
    EXPECT_EQ(w.frames(), 0u);
    EXPECT_NE(w.recovery_note().find("s.h5md.damaged"), std::string::npos) << w.recovery_note();
    w.write(synthetic_frame(101, 3, 400));
  }
  EXPECT_EQ(std::filesystem::file_size(dir / "s.h5md.damaged"), size / 2);
  const auto file = io::read_h5md(dir / "s.h5md");
  ASSERT_EQ(file.frames.size(), 1u);
  EXPECT_EQ(file.frames[0].step, 400);
  EXPECT_NE(slurp(dir / "s.h5md.xmf").find("frame 0"), std::string::npos);
}

TEST(H5md, AFileHeldOpenElsewhereIsInUseNotDamaged) {
  // HDF5 locks a file with flock(2); a lock taken on another open file description stands
  // for a reader in another process (h5py without SWMR).
  const char* locking = std::getenv("HDF5_USE_FILE_LOCKING");
  if (locking && std::string(locking) == "FALSE") GTEST_SKIP() << "HDF5 file locking is off";
  ScratchDir dir;
  {
    H5mdWriter w(dir / "s.h5md", sample_scene());
    w.write(synthetic_frame(101, 0));
  }
  const int fd = ::open((dir / "s.h5md").c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_SH), 0);
  try {
    H5mdWriter::resume(dir / "s.h5md", 1000, sample_scene());
    ADD_FAILURE() << "opened a file another process holds";
  } catch (const io::FileUnavailable& e) {
    EXPECT_NE(std::string(e.what()).find("another process"), std::string::npos) << e.what();
  }
  ::close(fd);
  EXPECT_FALSE(std::filesystem::exists(dir / "s.h5md.damaged"));
  EXPECT_EQ(io::read_h5md(dir / "s.h5md").frames.size(), 1u);
}

TEST(H5md, ResumeKeepsTheFramesEveryElementHolds) {
  // A writer killed part-way through a frame leaves position/step one row longer than the
  // values (step is appended first). Resume once refused such a file ("elements have
  // different frame counts"); it keeps the frames every element holds, as the time series
  // keeps its whole rows.
  ScratchDir dir;
  {
    H5mdWriter w(dir / "cut.h5md", sample_scene());
    for (int f = 0; f < 3; ++f) w.write(synthetic_frame(11, f));  // steps 100, 200, 300
  }
  iotest::extend_rows(dir / "cut.h5md", "/particles/all/position/step", 1);
  iotest::extend_rows(dir / "cut.h5md", "/particles/all/position/time", 1);
  {
    H5mdWriter w = H5mdWriter::resume(dir / "cut.h5md", 1000, sample_scene());
    EXPECT_EQ(w.frames(), 3u);
    w.write(synthetic_frame(11, 3, 400));
  }
  const auto file = io::read_h5md(dir / "cut.h5md");
  ASSERT_EQ(file.frames.size(), 4u);
  EXPECT_EQ(file.frames[2].step, 300);
  EXPECT_EQ(file.frames[3].step, 400);
}

TEST(H5md, XdmfSidecarPointsAtEveryFrame) {
  ScratchDir dir;
  {
    H5mdWriter w(dir / "x.h5md", sample_scene());
    for (int f = 0; f < 3; ++f) w.write(synthetic_frame(11, f));
  }
  const std::string xmf = slurp(dir / "x.h5md.xmf");
  EXPECT_NE(xmf.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_NE(xmf.find("TopologyType=\"Polyvertex\""), std::string::npos);
  EXPECT_NE(xmf.find("x.h5md:/xdmf/position/2</DataItem>"), std::string::npos);
  EXPECT_NE(xmf.find("x.h5md:/xdmf/connectivity</DataItem>"), std::string::npos);
  EXPECT_EQ(xmf.find("HyperSlab"), std::string::npos);
  EXPECT_NE(xmf.find("<Time Value=\"1.5\"/>"), std::string::npos);
  for (const char* a : {"velocity", "species", "diameter"}) {
    EXPECT_NE(xmf.find(std::string("Attribute Name=\"") + a + "\""), std::string::npos) << a;
  }
  std::size_t grids = 0;
  for (std::size_t p = xmf.find("<Grid Name=\"frame"); p != std::string::npos;
       p = xmf.find("<Grid Name=\"frame", p + 1)) {
    ++grids;
  }
  EXPECT_EQ(grids, 3u);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.h5md.xmf.tmp"));
}

TEST(H5md, DamagedFilesAreClearErrors) {
  ScratchDir dir;
  {
    H5mdWriter w(dir / "s.h5md", sample_scene());
    for (int f = 0; f < 3; ++f) w.write(synthetic_frame(501, f));
  }
  std::filesystem::copy_file(dir / "s.h5md", dir / "cut.h5md");
  iotest::truncate_to(dir / "cut.h5md", 0.5);
  EXPECT_THROW(H5mdReader(dir / "cut.h5md"), FileFormatError);

  std::filesystem::copy_file(dir / "s.h5md", dir / "nopos.h5md");
  iotest::delete_link(dir / "nopos.h5md", "/particles/all/position");
  try {
    H5mdReader r(dir / "nopos.h5md");
    FAIL();
  } catch (const FileFormatError& e) {
    EXPECT_EQ(e.object(), "/particles/all/position/value");
  }
  std::filesystem::copy_file(dir / "s.h5md", dir / "shape.h5md");
  iotest::reshape_dataset(dir / "shape.h5md", "/particles/all/position/value", {3, 501, 2});
  EXPECT_THROW(H5mdReader(dir / "shape.h5md"), FileFormatError);

  const Scene scene = iotest::small_scene();
  io::write_checkpoint(dir / "ckpt.h5", iotest::random_state(5, 1, 1), scene, "");
  try {
    H5mdReader r(dir / "ckpt.h5");
    FAIL();
  } catch (const FileFormatError& e) {
    EXPECT_EQ(e.object(), "/h5md");
  }
  EXPECT_THROW(H5mdWriter::resume(dir / "ckpt.h5", 0, scene), FileFormatError);
}

TEST(H5md, DiskFullIsAWriteErrorAndEarlierFramesStayReadable) {
  ScratchDir dir;
  const iotest::TinyDisk disk(dir / "tiny", "300k");
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): " << disk.error();
  std::size_t written = 0;
  {
    H5mdWriter w(dir / "tiny" / "s.h5md", sample_scene());
    try {
      for (int f = 0; f < 1000; ++f, ++written) w.write(synthetic_frame(1003, f));
      FAIL() << "the disk never filled";
    } catch (const io::WriteError& e) {
      EXPECT_NE(std::string(e.what()).find("disk full"), std::string::npos) << e.what();
    }
  }
  EXPECT_GT(written, 2u);
  EXPECT_EQ(H5mdReader(dir / "tiny" / "s.h5md").info().frames, written);
}

TEST(H5md, CutAtAnyLengthIsAClearError) {
  ScratchDir dir;
  {
    H5mdWriter w(dir / "s.h5md", sample_scene());
    for (int f = 0; f < 3; ++f) w.write(synthetic_frame(201, f));
  }
  const auto size = std::filesystem::file_size(dir / "s.h5md");
  for (std::uintmax_t cut = 0; cut < size; cut += std::max<std::uintmax_t>(size / 97, 1)) {
    std::filesystem::copy_file(dir / "s.h5md", dir / "cut.h5md",
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(dir / "cut.h5md", cut);
    EXPECT_THROW(io::read_h5md(dir / "cut.h5md"), FileFormatError) << cut;
  }
}

TEST(H5md, MakeFrameCopiesTheEngineArrays) {
  Particles p;
  p.x = {1, 2};
  p.y = {3, 4};
  p.z = {5, 6};
  p.vx = {0.5, 0.25};
  p.vy = {-0.5, -0.25};
  p.vz = {0.125, 0.0625};
  p.diameter = {1.1, 2.2};
  p.species = {0, 1};
  p.id = {1, 0};
  const Frame f = io::make_frame(p, 7, 1.5, 0.1);
  EXPECT_EQ(f.step, 7);
  EXPECT_EQ(f.time, 1.5);
  EXPECT_EQ(f.revolutions, 0.1);
  EXPECT_EQ(f.id, p.id);
  EXPECT_EQ(f.species, p.species);
  const auto as_float = [](const std::vector<double>& v) {
    return std::vector<float>(v.begin(), v.end());
  };
  EXPECT_EQ(f.x, as_float(p.x));
  EXPECT_EQ(f.y, as_float(p.y));
  EXPECT_EQ(f.z, as_float(p.z));
  EXPECT_EQ(f.vx, as_float(p.vx));
  EXPECT_EQ(f.vy, as_float(p.vy));
  EXPECT_EQ(f.vz, as_float(p.vz));
  EXPECT_EQ(f.diameter, as_float(p.diameter));
  // During the growth stage the frame shows the diameters contacts act at.
  const Frame g = io::make_frame(p, 7, 1.5, 0.1, 0.5);
  EXPECT_EQ(g.diameter, (std::vector<float>{0.55f, 1.1f}));
  EXPECT_EQ(g.x, f.x);
}

}  // namespace
}  // namespace grancyl
