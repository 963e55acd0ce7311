// Checkpoints: bitwise round trip, bitwise restart of a real run, refusal of a foreign physics
// setup, clear errors for damaged files, rotation, and a full disk.
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <functional>

#include "grancyl/io/checkpoint.hpp"
#include "grancyl/scene_file.hpp"
#include "h5_surgery.hpp"
#include "io_test_helpers.hpp"

namespace grancyl {
namespace {

using io::CheckpointMismatch;
using io::CheckpointRotation;
using io::FileFormatError;
using io::WriteError;
using iotest::random_state;
using iotest::same_bits;
using iotest::ScratchDir;
using iotest::small_scene;

void expect_same_state(const SimulationState& a, const SimulationState& b) {
  const Particles& p = a.particles;
  const Particles& q = b.particles;
  const std::vector<std::pair<const std::vector<double>*, const std::vector<double>*>> arrays{
      {&p.x, &q.x},
      {&p.y, &q.y},
      {&p.z, &q.z},
      {&p.vx, &q.vx},
      {&p.vy, &q.vy},
      {&p.vz, &q.vz},
      {&p.wx, &q.wx},
      {&p.wy, &q.wy},
      {&p.wz, &q.wz},
      {&p.fx, &q.fx},
      {&p.fy, &q.fy},
      {&p.fz, &q.fz},
      {&p.tx, &q.tx},
      {&p.ty, &q.ty},
      {&p.tz, &q.tz},
      {&p.diameter, &q.diameter},
      {&p.inv_mass, &q.inv_mass},
      {&p.inv_inertia, &q.inv_inertia},
      {&p.uwx, &q.uwx},
      {&p.uwy, &q.uwy},
      {&p.uwz, &q.uwz},
      {&a.ref_x, &b.ref_x},
      {&a.ref_y, &b.ref_y},
      {&a.ref_z, &b.ref_z}};
  for (std::size_t k = 0; k < arrays.size(); ++k) {
    EXPECT_TRUE(same_bits(*arrays[k].first, *arrays[k].second)) << "array " << k;
  }
  EXPECT_EQ(p.species, q.species);
  EXPECT_EQ(p.id, q.id);
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  for (std::size_t k = 0; k < a.contacts.size(); ++k) {
    EXPECT_EQ(a.contacts[k].id_i, b.contacts[k].id_i);
    EXPECT_EQ(a.contacts[k].id_j, b.contacts[k].id_j);
    EXPECT_EQ(std::memcmp(&a.contacts[k].ux, &b.contacts[k].ux, 3 * sizeof(double)), 0);
  }
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(std::memcmp(&a.time, &b.time, sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&a.omega, &b.omega, sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&a.phase, &b.phase, sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&a.wall_angle, &b.wall_angle, sizeof(double)), 0);
  ASSERT_EQ(a.wall_contacts.size(), b.wall_contacts.size());
  for (std::size_t k = 0; k < a.wall_contacts.size(); ++k) {
    EXPECT_EQ(a.wall_contacts[k].id, b.wall_contacts[k].id);
    EXPECT_EQ(a.wall_contacts[k].site, b.wall_contacts[k].site);
    EXPECT_EQ(std::memcmp(&a.wall_contacts[k].ux, &b.wall_contacts[k].ux, 3 * sizeof(double)), 0);
  }
  EXPECT_EQ(std::memcmp(&a.grow, &b.grow, sizeof(double)), 0);
}

template <class E>
E expect_throw(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception: " << e.what();
    throw;
  }
  ADD_FAILURE() << "no exception";
  throw std::runtime_error("no exception");
}

TEST(Checkpoint, RoundTripIsBitForBit) {
  ScratchDir dir;
  const Scene scene = small_scene();
  const SimulationState s = random_state(777, 321, 7);
  io::write_checkpoint(dir / "a.h5", s, scene, scene_to_toml(scene));
  EXPECT_FALSE(std::filesystem::exists(dir / "a.h5.tmp"));
  expect_same_state(s, io::read_checkpoint(dir / "a.h5", scene));
}

TEST(Checkpoint, EmptyContactsAndNoReferencePositions) {
  ScratchDir dir;
  const Scene scene = small_scene();
  SimulationState s = random_state(10, 0, 3);
  s.ref_x.clear();
  s.ref_y.clear();
  s.ref_z.clear();
  io::write_checkpoint(dir / "a.h5", s, scene, "");
  expect_same_state(s, io::read_checkpoint(dir / "a.h5", scene));
  EXPECT_EQ(io::read_checkpoint_scene_toml(dir / "a.h5"), "");
}

TEST(Checkpoint, InfoAndSceneText) {
  ScratchDir dir;
  Scene scene = small_scene();
  scene.name = "info test";
  const std::string toml = scene_to_toml(scene);
  io::write_checkpoint(dir / "a.h5", random_state(50, 5, 1), scene, toml);
  const std::time_t after = std::time(nullptr);  // taken just after the write
  const auto info = io::read_checkpoint_info(dir / "a.h5");
  EXPECT_EQ(info.format_version, io::kCheckpointFormatVersion);
  EXPECT_EQ(info.build_id, io::build_id());
  EXPECT_NE(info.build_id.find("grancyl"), std::string::npos);
  EXPECT_EQ(info.scene_toml, toml);
  EXPECT_EQ(info.physics, io::physics_fields(scene));
  EXPECT_EQ(info.step, 123456789012);
  EXPECT_EQ(info.particles, 50u);
  EXPECT_EQ(info.contacts, 5u);
  // ISO 8601 in UTC, the write's own second: read back with timegm (UTC, not local time).
  ASSERT_EQ(info.created.size(), 20u);  // 2024-01-02T03:04:05Z
  std::tm t{};
  const char* end = strptime(info.created.c_str(), "%Y-%m-%dT%H:%M:%SZ", &t);
  ASSERT_NE(end, nullptr) << info.created;
  EXPECT_EQ(*end, '\0');
  const std::time_t created = timegm(&t);
  EXPECT_GE(created, after - 120) << info.created;  // the write came just before `after`,
  EXPECT_LE(created, after) << info.created;        // by at most the test's own run time
  const Scene back = io::read_checkpoint_scene(dir / "a.h5");
  EXPECT_EQ(back.name, "info test");
  EXPECT_EQ(io::physics_fields(back), io::physics_fields(scene));
}

TEST(Checkpoint, RefusesDifferentPhysicsNamingTheKey) {
  ScratchDir dir;
  const Scene scene = small_scene();
  io::write_checkpoint(dir / "a.h5", random_state(20, 2, 1), scene, "");
  Scene other = scene;
  other.force.k_n = 2000;
  const auto e =
      expect_throw<CheckpointMismatch>([&] { io::read_checkpoint(dir / "a.h5", other); });
  EXPECT_EQ(e.key(), "forces.k_n");
  EXPECT_EQ(e.stored(), "1000");
  EXPECT_EQ(e.expected(), "2000");
  EXPECT_NE(std::string(e.what()).find("forces.k_n"), std::string::npos);
  EXPECT_NE(std::string(e.what()).find("a.h5"), std::string::npos);

  other = scene;
  other.force.mu[1][1] = 0.4;
  EXPECT_EQ(
      expect_throw<CheckpointMismatch>([&] { io::read_checkpoint(dir / "a.h5", other); }).key(),
      "forces.mu_bb");
  other = scene;
  other.drum.periodic = true;
  EXPECT_EQ(
      expect_throw<CheckpointMismatch>([&] { io::read_checkpoint(dir / "a.h5", other); }).key(),
      "drum.periodic");
  other = scene;
  other.dt = std::nextafter(scene.dt, 1.0);  // one ulp is a different run
  EXPECT_EQ(
      expect_throw<CheckpointMismatch>([&] { io::read_checkpoint(dir / "a.h5", other); }).key(),
      "dt");
}

TEST(Checkpoint, AcceptsChangesThatDoNotAffectTheTrajectory) {
  ScratchDir dir;
  const Scene scene = small_scene();
  io::write_checkpoint(dir / "a.h5", random_state(20, 2, 1), scene, "");
  Scene other = scene;
  other.name = "renamed";
  other.revolutions = 500;
  other.threads = 7;
  other.output.sample_interval = 0.1;
  other.output.checkpoints_kept = 9;
  other.output.snapshot_every = 4;
  EXPECT_NO_THROW(io::read_checkpoint(dir / "a.h5", other));
  // Omega is steerable state: a steered run's checkpoint holds the Omega it turned at, which
  // the scene's starting value need not equal; the state keeps its own.
  SimulationState steered = random_state(20, 2, 1);
  steered.omega = 0.7;
  Scene at_steer = scene;
  at_steer.drum.omega = 0.7;
  io::write_checkpoint(dir / "b.h5", steered, at_steer, "");
  EXPECT_EQ(io::read_checkpoint(dir / "b.h5", scene).omega, 0.7);
}

TEST(Checkpoint, RefusesAnotherFormatVersion) {
  ScratchDir dir;
  const Scene scene = small_scene();
  io::write_checkpoint(dir / "a.h5", random_state(20, 2, 1), scene, "");
  iotest::set_int_attribute(dir / "a.h5", "/", "format_version", 99);
  const auto e =
      expect_throw<CheckpointMismatch>([&] { io::read_checkpoint(dir / "a.h5", scene); });
  EXPECT_EQ(e.key(), "format_version");
  EXPECT_EQ(e.stored(), "99");
}

TEST(Checkpoint, TruncatedFileIsAClearError) {
  ScratchDir dir;
  const Scene scene = small_scene();
  io::write_checkpoint(dir / "a.h5", random_state(2000, 100, 1), scene, "");
  for (double fraction : {0.5, 0.9, 0.01}) {
    std::filesystem::copy_file(dir / "a.h5", dir / "cut.h5",
                               std::filesystem::copy_options::overwrite_existing);
    iotest::truncate_to(dir / "cut.h5", fraction);
    const auto e =
        expect_throw<FileFormatError>([&] { io::read_checkpoint(dir / "cut.h5", scene); });
    EXPECT_EQ(e.file(), dir / "cut.h5");
    EXPECT_NE(std::string(e.what()).find("cut.h5"), std::string::npos) << e.what();
  }
}

// Cut anywhere, a checkpoint is a FileFormatError, never a crash or a state with missing data.
TEST(Checkpoint, CutAtAnyLengthIsAClearError) {
  ScratchDir dir;
  const Scene scene = small_scene();
  io::write_checkpoint(dir / "a.h5", random_state(300, 40, 1), scene, "x = 1\n");
  const auto size = std::filesystem::file_size(dir / "a.h5");
  for (std::uintmax_t cut = 0; cut < size; cut += std::max<std::uintmax_t>(size / 97, 1)) {
    std::filesystem::copy_file(dir / "a.h5", dir / "cut.h5",
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(dir / "cut.h5", cut);
    EXPECT_THROW(io::read_checkpoint(dir / "cut.h5", scene), FileFormatError) << cut;
  }
}

TEST(Checkpoint, ForeignFilesAreClearErrors) {
  ScratchDir dir;
  const Scene scene = small_scene();
  iotest::write_text(dir / "text.h5", "this is not HDF5\n");
  auto e = expect_throw<FileFormatError>([&] { io::read_checkpoint(dir / "text.h5", scene); });
  EXPECT_NE(std::string(e.what()).find("not an HDF5 file"), std::string::npos) << e.what();
  iotest::write_text(dir / "empty.h5", "");
  expect_throw<FileFormatError>([&] { io::read_checkpoint(dir / "empty.h5", scene); });
  e = expect_throw<FileFormatError>([&] { io::read_checkpoint(dir / "missing.h5", scene); });
  EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
  expect_throw<FileFormatError>([&] { io::read_checkpoint(dir.path(), scene); });
}

TEST(Checkpoint, DamagedStructureNamesTheDataset) {
  ScratchDir dir;
  const Scene scene = small_scene();
  const auto make = [&] {
    io::write_checkpoint(dir / "a.h5", random_state(40, 6, 1), scene, "");
    return dir / "a.h5";
  };
  iotest::delete_link(make(), "/contacts");
  auto e = expect_throw<FileFormatError>([&] { io::read_checkpoint(dir / "a.h5", scene); });
  EXPECT_EQ(e.object(), "/contacts/id_i");
  EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos);

  iotest::reshape_dataset(make(), "/contacts/u", {6, 2});
  e = expect_throw<FileFormatError>([&] { io::read_checkpoint(dir / "a.h5", scene); });
  EXPECT_EQ(e.object(), "/contacts/u");
  EXPECT_NE(std::string(e.what()).find("[6, 2]"), std::string::npos) << e.what();

  iotest::reshape_dataset(make(), "/particles/vy", {41});
  e = expect_throw<FileFormatError>([&] { io::read_checkpoint(dir / "a.h5", scene); });
  EXPECT_EQ(e.object(), "/particles/vy");

  iotest::reshape_dataset(make(), "/particles/id", {40});
  e = expect_throw<FileFormatError>([&] { io::read_checkpoint(dir / "a.h5", scene); });
  EXPECT_NE(std::string(e.what()).find("float64"), std::string::npos) << e.what();

  iotest::delete_link(make(), "/state/step");
  e = expect_throw<FileFormatError>([&] { io::read_checkpoint(dir / "a.h5", scene); });
  EXPECT_EQ(e.object(), "/state/step");
}

TEST(Checkpoint, FlippedBitIsDetectedByTheChecksum) {
  ScratchDir dir;
  const Scene scene = small_scene();
  io::write_checkpoint(dir / "a.h5", random_state(1000, 10, 1), scene, "");
  const haddr_t at = iotest::chunk_address(dir / "a.h5", "/particles/vx");
  ASSERT_NE(at, HADDR_UNDEF);
  iotest::flip_byte(dir / "a.h5", at + 100);
  const auto e = expect_throw<FileFormatError>([&] { io::read_checkpoint(dir / "a.h5", scene); });
  EXPECT_EQ(e.object(), "/particles/vx");
}

TEST(Checkpoint, AFlippedBitInAScalarOrTheSceneTextIsDetectedByTheDigest) {
  // Scalar datasets cannot be chunked, so HDF5 gives them no checksum: a flipped bit in the
  // phase once restarted the run 125 steps off, one in Omega as a steer "at the resume".
  ScratchDir dir;
  const Scene scene = small_scene();
  const SimulationState state = random_state(200, 10, 1);
  for (const char* name : {"/state/phase", "/state/omega", "/state/step", "/state/time",
                           "/state/grow", "/run/samples_taken", "/scene/physics"}) {
    const auto file = dir / "a.h5";
    io::write_checkpoint(file, state, scene, "name = \"x\"\n", std::int64_t{7});
    expect_same_state(state, io::read_checkpoint(file, scene));  // intact: reads
    const haddr_t at = iotest::dataset_address(file, name);
    ASSERT_NE(at, HADDR_UNDEF) << name;
    iotest::flip_byte(file, at + (std::string(name) == "/scene/physics" ? 2 : 6));
    auto e = expect_throw<FileFormatError>([&] { io::read_checkpoint(file, scene); });
    EXPECT_EQ(e.object(), "/@scalars_fnv1a") << name;
    e = expect_throw<FileFormatError>([&] { io::read_checkpoint_info(file); });
    EXPECT_EQ(e.object(), "/@scalars_fnv1a") << name;
  }
  // Another format version is reported as such, not as a digest mismatch.
  io::write_checkpoint(dir / "v2.h5", state, scene, "", std::int64_t{7});
  iotest::set_int_attribute(dir / "v2.h5", "/", "format_version", 2);
  iotest::flip_byte(dir / "v2.h5", iotest::dataset_address(dir / "v2.h5", "/state/phase") + 6);
  expect_throw<io::CheckpointMismatch>([&] { io::read_checkpoint(dir / "v2.h5", scene); });
  // A file without the digest (written before it) reads as before.
  io::write_checkpoint(dir / "old.h5", state, scene, "", std::int64_t{7});
  iotest::delete_attribute(dir / "old.h5", "/", "scalars_fnv1a");
  expect_same_state(state, io::read_checkpoint(dir / "old.h5", scene));
}

TEST(Checkpoint, FailedWriteLeavesThePreviousFileAlone) {
  ScratchDir dir;
  const Scene scene = small_scene();
  const SimulationState good = random_state(30, 3, 1);
  io::write_checkpoint(dir / "a.h5", good, scene, "");
  SimulationState bad = random_state(30, 3, 2);
  bad.particles.vz.pop_back();
  expect_throw<WriteError>([&] { io::write_checkpoint(dir / "a.h5", bad, scene, ""); });
  expect_same_state(good, io::read_checkpoint(dir / "a.h5", scene));
  expect_throw<WriteError>(
      [&] { io::write_checkpoint(dir / "no" / "such" / "dir.h5", good, scene, ""); });
}

TEST(CheckpointRotation, KeepsTheNewestK) {
  ScratchDir dir;
  const Scene scene = small_scene();
  const CheckpointRotation rot(dir / "run", 3);
  for (std::int64_t step : {100, 200, 300, 400, 500}) {
    SimulationState s = random_state(20, 2, static_cast<std::uint64_t>(step));
    s.step = step;
    EXPECT_EQ(rot.write(s, scene, ""), rot.path_for(step));
  }
  const auto files = rot.list();
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files[0].filename(), "ckpt-000000000300.h5");
  EXPECT_EQ(files[2].filename(), "ckpt-000000000500.h5");
  const auto found = rot.newest_readable(scene);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->state.step, 500);
  EXPECT_TRUE(found->skipped.empty());
}

TEST(CheckpointRotation, FallsBackPastADamagedNewest) {
  ScratchDir dir;
  const Scene scene = small_scene();
  const CheckpointRotation rot(dir.path(), 4);
  for (std::int64_t step : {10, 20, 30}) {
    SimulationState s = random_state(500, 20, 1);
    s.step = step;
    rot.write(s, scene, "");
  }
  iotest::truncate_to(rot.path_for(30), 0.5);
  iotest::write_text(dir / "ckpt-000000000040.h5", "garbage");
  iotest::write_text(dir / "ckpt-000000000050.h5.tmp", "an interrupted write");
  auto found = rot.newest_readable(scene);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->state.step, 20);
  EXPECT_EQ(found->file, rot.path_for(20));
  ASSERT_EQ(found->skipped.size(), 2u);
  EXPECT_NE(found->skipped[0].find("ckpt-000000000040.h5"), std::string::npos);

  rot.prune();
  EXPECT_FALSE(std::filesystem::exists(dir / "ckpt-000000000050.h5.tmp"));

  Scene other = scene;
  other.gravity = 1;
  EXPECT_THROW(rot.newest_readable(other), CheckpointMismatch);

  for (const auto& f : rot.list()) iotest::write_text(f, "x");
  EXPECT_FALSE(rot.newest_readable(scene));
  EXPECT_FALSE(CheckpointRotation(dir / "nothing-here").newest_readable(scene));
}

// A real restart: N steps straight equal N/2 steps, a checkpoint on disk, and N/2 more.
TEST(Checkpoint, RestartFromFileIsBitwiseIdenticalToAStraightRun) {
  ScratchDir dir;
  const Scene scene = small_scene();
  Simulation straight(scene);
  straight.run(2000);
  {
    Simulation first(scene);
    first.run(1000);
    ASSERT_FALSE(first.save_state().contacts.empty());
    io::write_checkpoint(dir / "half.h5", first.save_state(), scene, scene_to_toml(scene));
  }
  Simulation resumed(scene, io::read_checkpoint(dir / "half.h5", scene));
  EXPECT_EQ(resumed.step_count(), 1000);
  resumed.run(1000);
  EXPECT_EQ(resumed.step_count(), straight.step_count());
  const Particles& p = straight.particles();
  const Particles& q = resumed.particles();
  EXPECT_EQ(p.id, q.id);
  for (auto [a, b] : {std::pair{&p.x, &q.x},
                      {&p.y, &q.y},
                      {&p.z, &q.z},
                      {&p.vx, &q.vx},
                      {&p.vy, &q.vy},
                      {&p.vz, &q.vz},
                      {&p.wx, &q.wx},
                      {&p.wy, &q.wy},
                      {&p.wz, &q.wz},
                      {&p.uwx, &q.uwx},
                      {&p.uwy, &q.uwy},
                      {&p.uwz, &q.uwz}}) {
    EXPECT_TRUE(same_bits(*a, *b));
  }
  EXPECT_EQ(straight.contact_history().size(), resumed.contact_history().size());
  EXPECT_EQ(std::memcmp(&p.x[0], &q.x[0], sizeof(double)), 0);
}

// Disk full: the write fails with an exception, and the checkpoint already there survives.
TEST(Checkpoint, DiskFullFailsCleanlyAndKeepsThePreviousCheckpoint) {
  ScratchDir dir;
  const auto mnt = dir / "tiny";
  const iotest::TinyDisk disk(mnt, "200k");
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): " << disk.error();
  const Scene scene = small_scene();
  const CheckpointRotation rot(mnt, 5);
  SimulationState small = random_state(100, 10, 1);
  small.step = 1;
  rot.write(small, scene, "");
  SimulationState big = random_state(5000, 10, 2);  // ~1 MB, the disk holds 200 kB
  big.step = 2;
  const auto e = expect_throw<WriteError>([&] { rot.write(big, scene, ""); });
  EXPECT_NE(std::string(e.what()).find("ckpt-000000000002.h5"), std::string::npos) << e.what();
  EXPECT_FALSE(std::filesystem::exists(rot.path_for(2)));
  EXPECT_FALSE(std::filesystem::exists(rot.path_for(2).string() + ".tmp"));
  // Overwriting the same name fails the same way and leaves the old contents.
  big.step = 1;
  expect_throw<WriteError>([&] { io::write_checkpoint(rot.path_for(1), big, scene, ""); });
  const auto found = rot.newest_readable(scene);
  ASSERT_TRUE(found);
  expect_same_state(small, found->state);
}

}  // namespace
}  // namespace grancyl
