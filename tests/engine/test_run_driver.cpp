// The run driver: a run paused, dropped and resumed from its checkpoint ends with exactly the
// bits of a run that never stopped; samples and time series follow the plan.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/io/timeseries.hpp"
#include "grancyl/run/initial_file.hpp"
#include "grancyl/run/run_driver.hpp"
#include "grancyl/scene_file.hpp"
#include "sim_helpers.hpp"

using namespace grancyl;
namespace fs = std::filesystem;

namespace {

Scene tiny() {
  Scene s = default_scene();
  s.drum.diameter = 10;
  s.drum.length = 8;
  s.drum.omega = 0.5;
  s.fill.n = 160;
  s.revolutions = 0.6;
  s.output.sample_interval = 0.1;
  s.output.checkpoint_interval = 0.25;
  s.threads = 1;
  return s;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("grancyl-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

SimulationState final_state(const fs::path& dir, const Scene& s) {
  io::CheckpointRotation rot(dir / "checkpoints", s.output.checkpoints_kept);
  auto found = rot.newest_readable(s);
  EXPECT_TRUE(found.has_value());
  return std::move(found->state);
}

bool same(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

TEST(RunDriver, FinishesPlanWithSamplesAndCheckpoints) {
  const auto dir = fresh_dir("plan");
  int samples = 0, checkpoints = 0, finished = 0;
  RunObserver obs;
  obs.on_sample = [&](const Sample& s) {
    ++samples;
    EXPECT_GE(s.s_a, 0.0);
    EXPECT_FALSE(s.axial_profile.empty());
  };
  obs.on_event = [&](const RunEvent& e) {
    checkpoints += e.kind == EventKind::kCheckpoint;
    finished += e.kind == EventKind::kFinished;
  };
  RunDriver d(tiny(), dir, obs);
  EXPECT_EQ(d.run(), RunOutcome::kFinished);
  EXPECT_GE(d.revolutions_done(), 0.6);
  EXPECT_EQ(samples, 7);      // t = 0 and every 0.1 revolution up to 0.6
  EXPECT_EQ(checkpoints, 3);  // 0.25, 0.5 and the final one
  EXPECT_EQ(finished, 1);
  const auto ts = io::read_timeseries(dir / "timeseries.h5");
  EXPECT_EQ(ts.rows(), 7u);
  fs::remove_all(dir);
  // A plan that ends on an interval checkpoint (0.5 = 2 x 0.25) writes and logs it once.
  std::vector<std::string> files;
  obs.on_event = [&](const RunEvent& e) {
    if (e.kind == EventKind::kCheckpoint) files.push_back(e.message.substr(0, e.message.find(' ')));
  };
  Scene even = tiny();
  even.revolutions = 0.5;
  RunDriver again(even, dir, obs);
  EXPECT_EQ(again.run(), RunOutcome::kFinished);
  ASSERT_EQ(files.size(), 2u);
  EXPECT_NE(files[0], files[1]);
  fs::remove_all(dir);
}

TEST(RunDriver, FreshStartOverAnAbortedAttemptKeepsNoneOfItsRows) {
  // An attempt killed before its first checkpoint left rows at steps 0 and 300; the new run
  // starts from step 0 and must not keep either (it once kept the step-0 row twice).
  const auto dir = fresh_dir("aborted");
  fs::create_directories(dir);
  {
    io::TimeSeriesWriter w(dir / "timeseries.h5", 4, 5);
    Sample s;
    for (std::int64_t step : {0, 300}) {
      s.step = step;
      s.revolutions = 0.1 * static_cast<double>(step) / 300;
      w.append(s);
    }
  }
  RunDriver d(tiny(), dir, RunObserver{});
  EXPECT_EQ(d.run(), RunOutcome::kFinished);
  const auto ts = io::read_timeseries(dir / "timeseries.h5");
  ASSERT_EQ(ts.rows(), 7u);
  for (std::size_t r = 1; r < ts.rows(); ++r) EXPECT_GT(ts.step[r], ts.step[r - 1]) << "row " << r;
  fs::remove_all(dir);
}

TEST(RunDriver, PauseDropResumeIsBitwiseIdenticalToStraightRun) {
  const auto a = fresh_dir("straight"), b = fresh_dir("resumed");
  {
    RunDriver d(tiny(), a);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  {
    RunObserver obs;
    RunDriver* self = nullptr;
    obs.on_sample = [&](const Sample& s) {
      if (s.revolutions > 0.3 && self) self->request_pause();
    };
    RunDriver d(tiny(), b, obs);
    self = &d;
    ASSERT_EQ(d.run(), RunOutcome::kPaused);  // writes a checkpoint on pause
    EXPECT_LT(d.revolutions_done(), 0.6);
  }
  {
    RunDriver d(tiny(), b);  // a new process would do the same: resume from the checkpoint
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const auto sa = final_state(a, tiny()), sb = final_state(b, tiny());
  EXPECT_EQ(sa.step, sb.step);
  EXPECT_TRUE(same(sa.particles.x, sb.particles.x));
  EXPECT_TRUE(same(sa.particles.vy, sb.particles.vy));
  EXPECT_TRUE(same(sa.particles.wz, sb.particles.wz));
  const auto ta = io::read_timeseries(a / "timeseries.h5"),
             tb = io::read_timeseries(b / "timeseries.h5");
  ASSERT_EQ(ta.rows(), tb.rows());
  EXPECT_EQ(ta.step, tb.step);
  EXPECT_TRUE(same(ta.s_r, tb.s_r));
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(RunDriver, AnEditedOmegaTakesEffectAtTheResume) {
  // The scene file's Omega was changed between two `grancyl run`s: the run goes on from its
  // checkpoint at the new speed, with a milestone saying so (and not at the checkpoint's).
  const auto dir = fresh_dir("edited-omega");
  {
    RunObserver obs;
    RunDriver* self = nullptr;
    obs.on_sample = [&](const Sample& s) {
      if (s.revolutions > 0.3 && self) self->request_pause();
    };
    RunDriver d(tiny(), dir, obs);
    self = &d;
    ASSERT_EQ(d.run(), RunOutcome::kPaused);
  }
  Scene faster = tiny();
  faster.drum.omega = 0.8;
  std::vector<std::string> milestones;
  RunObserver obs;
  obs.on_event = [&](const RunEvent& e) {
    if (e.kind == EventKind::kMilestone) milestones.push_back(e.message);
  };
  {
    RunDriver d(faster, dir, obs);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  ASSERT_FALSE(milestones.empty());
  EXPECT_EQ(milestones.front().rfind("omega changed from 0.5 to 0.8 at the resume", 0), 0u)
      << milestones.front();
  EXPECT_EQ(final_state(dir, faster).omega, 0.8);
  fs::remove_all(dir);
}

TEST(RunDriver, AMilestoneAtACheckpointSurvivesACrashRightAfterIt) {
  // The interval checkpoint at revolution 10 was written before the "revolution 10" milestone
  // was logged. A process killed between the two lost the milestone for good: the resume
  // counts milestones on from that checkpoint.
  const auto dir = fresh_dir("milestone");
  const fs::path log = dir.string() + ".events";
  Scene s = tiny();
  s.fill.n = 60;
  s.revolutions = 10.2;
  s.output.checkpoint_interval = 5;
  s.output.sample_interval = 0.5;
  EXPECT_EXIT(
      {
        std::ofstream out(log);
        RunObserver obs;
        obs.on_event = [&](const RunEvent& e) {
          out << e.message << "\n" << std::flush;
          if (e.kind == EventKind::kCheckpoint && e.revolutions >= 10) std::_Exit(3);
        };
        RunDriver d(s, dir, obs);
        d.run();
        std::_Exit(0);
      },
      ::testing::ExitedWithCode(3), "");
  std::vector<std::string> messages;
  {
    std::ifstream in(log);
    for (std::string line; std::getline(in, line);) messages.push_back(line);
  }
  RunObserver obs;
  obs.on_event = [&](const RunEvent& e) { messages.push_back(e.message); };
  RunDriver d(s, dir, obs);
  ASSERT_EQ(d.run(), RunOutcome::kFinished);
  EXPECT_EQ(std::count(messages.begin(), messages.end(), "revolution 10"), 1)
      << ::testing::PrintToString(messages);
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(RunDriver, CheckpointRequestsAreNumberedAndServedByTheNextCheckpoint) {
  // Two requests before the run starts: one checkpoint after both serves both; a request
  // counts as served only once its checkpoint is on disk (checkpoints_served before the event).
  const auto dir = fresh_dir("requests");
  int requested = 0;
  std::uint64_t served_at_event = 0;
  RunObserver obs;
  RunDriver* self = nullptr;
  obs.on_event = [&](const RunEvent& e) {
    if (e.kind == EventKind::kCheckpoint && e.message.ends_with("(requested)")) {
      ++requested;
      served_at_event = self->checkpoints_served();
      EXPECT_TRUE(fs::exists(e.message.substr(0, e.message.rfind(" ("))));
    }
  };
  RunDriver d(tiny(), dir, obs);
  self = &d;
  EXPECT_EQ(d.checkpoints_served(), 0u);
  const std::uint64_t first = d.request_checkpoint(), second = d.request_checkpoint();
  EXPECT_EQ(second, first + 1);
  ASSERT_EQ(d.run(), RunOutcome::kFinished);
  EXPECT_EQ(requested, 1);
  EXPECT_EQ(served_at_event, second);
  EXPECT_EQ(d.checkpoints_served(), second);
  fs::remove_all(dir);
}

TEST(RunDriver, CancelStopsAtTheNextStepBoundary) {
  const auto dir = fresh_dir("cancel");
  RunObserver obs;
  RunDriver* self = nullptr;
  obs.on_sample = [&](const Sample& s) {
    if (s.step > 0 && self) self->request_cancel();
  };
  RunDriver d(tiny(), dir, obs);
  self = &d;
  EXPECT_EQ(d.run(), RunOutcome::kCancelled);
  EXPECT_LT(d.revolutions_done(), 0.2);
  fs::remove_all(dir);
}

TEST(RunDriver, StartsFromAnotherRunsCheckpointFile) {
  const auto a = fresh_dir("source"), b = fresh_dir("from-file");
  {
    RunDriver d(tiny(), a);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  Scene s = tiny();
  s.fill.n.reset();
  s.fill.initial = InitialState::kFromFile;
  {
    io::CheckpointRotation rot(a / "checkpoints", 3);
    ASSERT_FALSE(rot.list().empty());
    s.fill.from_file = rot.list().back().string();
  }
  const auto src = final_state(a, tiny());
  // Every grain as the checkpoint holds it: position, velocity, spin, diameter, species.
  const Scene loaded = scene_with_particles_from_file(s);
  const Particles& p = src.particles;
  ASSERT_EQ(loaded.fill.particles.size(), p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const ParticleSpec& q = loaded.fill.particles[i];
    EXPECT_EQ(q.r, (std::array<double, 3>{p.x[i], p.y[i], p.z[i]})) << i;
    EXPECT_EQ(q.v, (std::array<double, 3>{p.vx[i], p.vy[i], p.vz[i]})) << i;
    EXPECT_EQ(q.w, (std::array<double, 3>{p.wx[i], p.wy[i], p.wz[i]})) << i;
    EXPECT_EQ(q.diameter, p.diameter[i]) << i;
    EXPECT_EQ(static_cast<int>(q.species), static_cast<int>(p.species[i])) << i;
  }
  EXPECT_GT(std::count(p.species.begin(), p.species.end(), 1), 0);  // both species present
  RunDriver d(s, b);
  ASSERT_EQ(d.particle_count(), src.particles.size());
  EXPECT_EQ(d.run(), RunOutcome::kFinished);
  ASSERT_TRUE(d.latest_frame());
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(RunDriver, StartsFromAnotherRunsSnapshotsLastFrame) {
  const auto a = fresh_dir("snap-source");
  Scene src = tiny();
  src.output.snapshot_every = 2;
  {
    RunDriver d(src, a);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const io::H5mdReader snaps(a / "snapshots.h5");
  ASSERT_GE(snaps.info().frames, 2u);
  const io::SnapshotFrame last = snaps.frame(snaps.info().frames - 1);
  Scene s = tiny();
  s.fill.n.reset();
  s.fill.initial = InitialState::kFromFile;
  s.fill.from_file = (a / "snapshots.h5").string();
  const Scene loaded = scene_with_particles_from_file(s);
  ASSERT_EQ(loaded.fill.particles.size(), last.x.size());
  for (std::size_t i = 0; i < last.x.size(); ++i) {  // the newest frame, not the first
    const ParticleSpec& q = loaded.fill.particles[i];
    EXPECT_EQ(q.r, (std::array<double, 3>{last.x[i], last.y[i], last.z[i]})) << i;
    EXPECT_EQ(q.v, (std::array<double, 3>{last.vx[i], last.vy[i], last.vz[i]})) << i;
    EXPECT_EQ(q.diameter, last.diameter[i]) << i;
    EXPECT_EQ(static_cast<int>(q.species), static_cast<int>(last.species[i])) << i;
  }
  EXPECT_NE(snaps.frame(0).x, last.x);  // the frames differ, so the choice is seen
  fs::remove_all(a);
}

TEST(RunDriver, AFileWhoseGrainsDoNotFitTheDrumIsRefusedNamingTheFile) {
  // A snapshot of a D = 10 drum loaded into a D = 6 one: `grancyl validate` said "valid" and
  // the run failed at step 0 with "left the drum ... dt is probably too large".
  const auto a = fresh_dir("snap-larger-drum");
  Scene src = tiny();
  src.revolutions = 0.1;
  src.output.snapshot_every = 1;
  {
    RunDriver d(src, a);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  Scene s = tiny();
  s.fill.n.reset();
  s.fill.initial = InitialState::kFromFile;
  for (const char* file : {"snapshots.h5", "checkpoints"}) {
    s.fill.from_file = std::string(file) == "checkpoints"
                           ? io::CheckpointRotation(a / "checkpoints", 2).list().back().string()
                           : (a / file).string();
    s.drum.diameter = 10;
    EXPECT_NO_THROW(scene_with_particles_from_file(s)) << file;  // its own drum: fits
    s.drum.diameter = 6;
    try {
      scene_with_particles_from_file(s);
      ADD_FAILURE() << "accepted " << file;
    } catch (const SceneError& e) {
      EXPECT_EQ(e.key(), "fill.from_file") << e.what();
      const std::string what = e.what();
      EXPECT_NE(what.find("its grains do not fit this scene"), std::string::npos) << what;
      EXPECT_NE(what.find("outside the drum"), std::string::npos) << what;
    }
  }
  fs::remove_all(a);
}

TEST(RunDriver, BlowUpStopsWithErrorAndLeavesLastCheckpoint) {
  const auto dir = fresh_dir("blowup");
  Scene s = tiny();
  s.dt = 0.04;  // far too large for k_n = 1000: blows up a dozen steps in
  s.fill.initial_speed = 3.0;
  // Checkpoints come at samples: one every 0.01 revolution (about 3 steps), so some are
  // written before the blow-up.
  s.output.sample_interval = 0.01;
  s.output.checkpoint_interval = 0.01;
  std::string error;
  std::int64_t error_step = -1;
  RunObserver obs;
  obs.on_event = [&](const RunEvent& e) {
    if (e.kind == EventKind::kError) {
      error = e.message;
      error_step = e.step;
    }
  };
  RunDriver d(s, dir, obs);
  EXPECT_EQ(d.run(), RunOutcome::kFailed);
  EXPECT_NE(error.find("step"), std::string::npos) << error;
  // The progress reading is the step it failed at, not the start of its last batch of steps.
  EXPECT_EQ(d.step(), error_step);
  EXPECT_NE(error.find("step " + std::to_string(error_step)), std::string::npos) << error;
  EXPECT_NE(d.last_error().find("particle"), std::string::npos) << d.last_error();
  // Every row that reached the time series is finite.
  const auto ts = io::read_timeseries(dir / "timeseries.h5");
  for (std::size_t r = 0; r < ts.rows(); ++r) {
    EXPECT_TRUE(std::isfinite(ts.s_a[r]));
    EXPECT_TRUE(std::isfinite(ts.kinetic_energy[r]));
  }
  // The last checkpoint before the blow-up is left, readable, from before it, with a finite
  // state: a resume (with a smaller dt, say) can start from it.
  io::CheckpointRotation rot(dir / "checkpoints", s.output.checkpoints_kept);
  const auto last = rot.newest_readable(s);
  ASSERT_TRUE(last.has_value()) << "no checkpoint left by the failed run";
  EXPECT_GT(last->state.step, 0);
  EXPECT_LE(last->state.step, error_step);  // the state the failing step started from, at most
  const Particles& q = last->state.particles;
  double worst = 0;  // its deepest pair overlap, below the blow-up bound
  for (std::size_t i = 0; i < q.size(); ++i) {
    ASSERT_TRUE(std::isfinite(q.x[i]) && std::isfinite(q.vx[i]));
    for (std::size_t j = i + 1; j < q.size(); ++j) {
      const double dx = q.x[i] - q.x[j], dy = q.y[i] - q.y[j], dz = q.z[i] - q.z[j];
      const double contact = 0.5 * last->state.grow * (q.diameter[i] + q.diameter[j]);
      worst = std::max(worst, 1 - std::sqrt(dx * dx + dy * dy + dz * dz) / contact);
    }
  }
  EXPECT_LT(worst, 0.5);
  fs::remove_all(dir);
}

TEST(RunDriver, ClockwiseDrumCountsRevolutionsToo) {
  const auto dir = fresh_dir("clockwise");
  Scene s = tiny();
  s.drum.omega = -0.5;
  s.revolutions = 0.2;
  RunDriver d(s, dir);
  EXPECT_EQ(d.run(), RunOutcome::kFinished);
  EXPECT_NEAR(d.revolutions_done(), 0.2, 0.01);
  fs::remove_all(dir);
}

TEST(RunDriver, AResumeWithOtherProfileSlicesIsRefusedNamingTheKey) {
  // The time series' columns keep one meaning: a resume with output.axial_bin edited to another
  // slicing stops before stepping, naming the key, and the file keeps its rows and geometry.
  const auto dir = fresh_dir("edited-bins");
  Scene s = tiny();
  s.revolutions = 0.1;
  {
    RunDriver d(s, dir);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const auto before = io::read_timeseries(dir / "timeseries.h5");
  EXPECT_EQ(before.geometry.drum_length, s.drum.length);
  EXPECT_EQ(before.geometry.slice_width, s.drum.length / before.axial_slices);
  EXPECT_EQ(before.geometry.bin_depth, s.output.radial_bin);
  Scene edited = s;
  edited.revolutions = 0.2;
  edited.output.axial_bin = s.output.axial_bin / 2;
  try {
    RunDriver d(edited, dir);
    d.run();
    ADD_FAILURE() << "resumed with other slices";
  } catch (const io::OutputMismatch& e) {
    EXPECT_EQ(e.key(), "output.axial_bin");
  }
  const auto after = io::read_timeseries(dir / "timeseries.h5");
  EXPECT_EQ(after.rows(), before.rows());
  EXPECT_EQ(after.axial_slices, before.axial_slices);
  // The directory's scene.toml is still the run's (plot --file of older files reads it).
  std::ifstream kept(dir / "scene.toml");
  const std::string text((std::istreambuf_iterator<char>(kept)), {});
  EXPECT_EQ(parse_scene(text).output.axial_bin, s.output.axial_bin);
  // With the scene's own slices it goes on.
  Scene more = s;
  more.revolutions = 0.2;
  RunDriver d(more, dir);
  EXPECT_EQ(d.run(), RunOutcome::kFinished);
  EXPECT_GT(io::read_timeseries(dir / "timeseries.h5").rows(), before.rows());
  fs::remove_all(dir);
}

TEST(RunDriver, PeriodicDrumCountsBandsRoundTheRing) {
  // Three presegregated blocks, big-small-big: at end caps three bands; in a periodic drum
  // the two big blocks meet across z = 0 and are one band, so the first sample counts two.
  Scene s = tiny();
  s.drum.length = 24;
  s.fill.n = 480;
  s.fill.initial = InitialState::kPresegregated;
  s.fill.blocks = 3;
  s.revolutions = 0.05;
  s.output.sample_interval = 0.05;
  s.output.axial_bin = 2.0;
  for (bool periodic : {false, true}) {
    s.drum.periodic = periodic;
    const auto dir = fresh_dir(periodic ? "ring-p" : "ring-c");
    std::vector<int> bands;
    RunObserver obs;
    obs.on_sample = [&](const Sample& x) { bands.push_back(x.bands); };
    RunDriver d(s, dir, obs);
    EXPECT_EQ(d.run(), RunOutcome::kFinished);
    ASSERT_FALSE(bands.empty());
    EXPECT_EQ(bands.front(), periodic ? 2 : 3) << (periodic ? "periodic" : "capped");
    fs::remove_all(dir);
  }
}

TEST(RunDriver, FreshStartOverAnAbortedAttemptsSnapshotsStartsTheFileAgain) {
  // An attempt killed before its first checkpoint left snapshot frames from step 0 on. The
  // fresh run's own step-0 frame once threw "got 0 after 0" out of run(), on every retry.
  const auto dir = fresh_dir("aborted-snapshots");
  Scene s = tiny();
  s.output.snapshot_every = 1;
  s.revolutions = 0.2;
  {
    RunDriver d(s, dir);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  fs::remove_all(dir / "checkpoints");  // as if killed before any checkpoint
  RunDriver again(s, dir);
  EXPECT_EQ(again.run(), RunOutcome::kFinished);
  const io::H5mdReader snaps(dir / "snapshots.h5");
  ASSERT_EQ(snaps.info().frames, 3u);  // steps 0, 0.1 and 0.2 revolutions, once each
  EXPECT_EQ(snaps.frame(0).step, 0);
  fs::remove_all(dir);
}

TEST(RunDriver, AFrameTakenWhileTheGrainsGrowShowsTheirGrownDiameters) {
  // A dense fill starts its grains small on the lattice and grows them (docs/model.md): the
  // step-0 frame must show the diameters contacts act at, so that a reader sees no overlap.
  // With the full diameters it showed pairs overlapping by up to 13 % of their diameter.
  const auto dir = fresh_dir("growing");
  Scene s = grancyl::testing::growing_drum();
  s.drum.omega = 0.5;  // as tiny()'s
  s.revolutions = 0.01;
  s.output.sample_interval = 0.01;
  s.output.snapshot_every = 1;
  const double scale = Simulation(s).diameter_scale();
  ASSERT_LT(scale, 0.95);  // the scene grows
  {
    RunDriver d(s, dir);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const io::SnapshotFrame f = io::H5mdReader(dir / "snapshots.h5").frame(0);
  const Simulation fresh(s);  // the same start, full-size diameters in particles()
  const auto& p = fresh.particles();
  ASSERT_EQ(f.diameter.size(), p.size());
  double worst = 0;  // largest overlap over the pair's contact diameter, all pairs
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t at =
        static_cast<std::size_t>(std::find(f.id.begin(), f.id.end(), p.id[i]) - f.id.begin());
    ASSERT_LT(at, f.id.size());
    EXPECT_NEAR(f.diameter[at], scale * p.diameter[i], 1e-6 * p.diameter[i]);  // float32
  }
  for (std::size_t i = 0; i < f.x.size(); ++i)
    for (std::size_t j = i + 1; j < f.x.size(); ++j) {
      const double dx = f.x[i] - f.x[j], dy = f.y[i] - f.y[j], dz = f.z[i] - f.z[j];
      const double contact = 0.5 * (f.diameter[i] + f.diameter[j]);
      worst = std::max(worst, 1 - std::sqrt(dx * dx + dy * dy + dz * dz) / contact);
    }
  EXPECT_LT(worst, 0.01);
  fs::remove_all(dir);
}

TEST(RunDriver, SnapshotsNameTheScenesAuthor) {
  const auto dir = fresh_dir("author");
  Scene s = tiny();
  s.output.snapshot_every = 1;
  s.output.author = "A. Researcher";
  s.revolutions = 0.1;
  RunDriver d(s, dir);
  ASSERT_EQ(d.run(), RunOutcome::kFinished);
  EXPECT_EQ(io::H5mdReader(dir / "snapshots.h5").info().author, "A. Researcher");
  fs::remove_all(dir);
}

TEST(RunDriver, SnapshotCadenceGoesOnAfterTheTimeSeriesIsLost) {
  // Snapshots every 2nd sample. On a resume the driver counts the samples taken from the time
  // series; here it is lost between the two halves of the run, and the count must follow from
  // the phase reached, or the snapshots after the resume land on the other samples.
  Scene s = tiny();
  s.output.snapshot_every = 2;
  s.revolutions = 1.0;
  auto snapshot_steps = [](const fs::path& dir) {
    const io::H5mdReader snaps(dir / "snapshots.h5");
    std::vector<std::int64_t> steps;
    for (std::size_t k = 0; k < snaps.info().frames; ++k) steps.push_back(snaps.frame(k).step);
    return steps;
  };
  const auto straight = fresh_dir("cadence-straight");
  {
    RunDriver d(s, straight);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const auto dir = fresh_dir("cadence-lost");
  Scene half = s;
  half.revolutions = 0.4;  // 5 samples before the resume: an odd count
  {
    RunDriver d(half, dir);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  { std::ofstream(dir / "timeseries.h5", std::ios::trunc) << "not HDF5\n"; }
  {
    RunDriver d(s, dir);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const auto want = snapshot_steps(straight);
  EXPECT_EQ(want.size(), 6u);  // samples 0, 2, 4, 6, 8, 10 of 0..10 (0.1 revolutions apart)
  const io::H5mdReader straight_snaps(straight / "snapshots.h5");
  EXPECT_EQ(straight_snaps.frame(0).step, 0);  // the start is a frame, and so is the end:
  // Every 0.2 revolutions, at the first step past each (a step is 4e-4 revolutions).
  EXPECT_NEAR(straight_snaps.frame(5).revolutions, 1.0, 5e-4);
  EXPECT_EQ(snapshot_steps(dir), want);
  fs::remove_all(straight);
  fs::remove_all(dir);
  // A first plan that ends off the sample grid (0.25: an extra sample at its end) and is then
  // extended: the checkpoint's own count keeps the cadence with the time series lost, as the
  // rows do when it is there (the phase alone would miss the end-of-plan sample).
  std::vector<std::int64_t> with_rows;
  for (bool lose : {false, true}) {
    const auto d = fresh_dir(lose ? "cadence-offgrid-lost" : "cadence-offgrid");
    Scene first = s;
    first.revolutions = 0.25;
    {
      RunDriver r(first, d);
      ASSERT_EQ(r.run(), RunOutcome::kFinished);
    }
    if (lose) std::ofstream(d / "timeseries.h5", std::ios::trunc) << "not HDF5\n";
    Scene more = s;
    more.revolutions = 0.5;
    {
      RunDriver r(more, d);
      ASSERT_EQ(r.run(), RunOutcome::kFinished);
    }
    if (lose)
      EXPECT_EQ(snapshot_steps(d), with_rows);
    else
      with_rows = snapshot_steps(d);
    fs::remove_all(d);
  }
  // Samples 0, 1, 2, 3 (revolutions 0, 0.1, 0.2 and the plan's end 0.25) of the first plan and
  // 4, 5, 6 (0.3, 0.4, 0.5) of the second: frames at 0, 2, 4 and 6.
  EXPECT_EQ(with_rows.size(), 4u);
}

TEST(RunDriver, ARunOfAnOlderBuildKeepsItsSnapshotSpacingWhenResumed) {
  // Builds before 2026-12-22 took frames at the k-th, 2k-th, ... sample (0-based 1, 3, 5 for
  // k = 2). Resumed by this build such a run goes on at that spacing, not at 0, k, 2k: frames
  // at 6, 8, 10 after 1, 3 would shift the spacing mid-file.
  const auto dir = fresh_dir("older-cadence");
  Scene s = tiny();
  s.revolutions = 0.4;  // samples 0..4
  s.output.snapshot_every = 1;
  {
    RunDriver d(s, dir);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const io::SnapshotFile all = io::read_h5md(dir / "snapshots.h5");
  ASSERT_EQ(all.frames.size(), 5u);
  {
    // The file an older build would have left with snapshot_every = 2.
    io::H5mdWriter older(dir / "snapshots.h5", s);
    for (std::size_t k : {1u, 3u}) {
      const io::SnapshotFrame& f = all.frames[k];
      Frame fr;
      fr.step = f.step;
      fr.time = f.time;
      fr.revolutions = f.revolutions;
      fr.id = f.id;
      for (std::size_t i = 0; i < f.x.size(); ++i) {
        for (auto [to, from] : {std::pair{&fr.x, &f.x},
                                {&fr.y, &f.y},
                                {&fr.z, &f.z},
                                {&fr.vx, &f.vx},
                                {&fr.vy, &f.vy},
                                {&fr.vz, &f.vz},
                                {&fr.diameter, &f.diameter}})
          to->push_back(static_cast<float>((*from)[i]));
        fr.species.push_back(f.species[i]);
      }
      older.write(fr);
    }
  }
  Scene more = s;
  more.revolutions = 1.0;  // samples 5..10
  more.output.snapshot_every = 2;
  {
    RunDriver d(more, dir);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const auto rows = io::read_timeseries(dir / "timeseries.h5");
  ASSERT_EQ(rows.rows(), 11u);
  const io::H5mdReader snaps(dir / "snapshots.h5");
  std::vector<std::int64_t> got, want;
  for (std::size_t k = 0; k < snaps.info().frames; ++k) got.push_back(snaps.frame(k).step);
  for (std::size_t r : {1u, 3u, 5u, 7u, 9u}) want.push_back(rows.step[r]);
  EXPECT_EQ(got, want);
  fs::remove_all(dir);
}

TEST(RunDriver, UnreadableCheckpointsAreNeverStartedOverOrOutranked) {
  const auto dir = fresh_dir("unreadable");
  Scene s = tiny();
  s.output.checkpoint_interval = 0.1;
  s.output.checkpoints_kept = 2;
  {
    RunDriver d(s, dir);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const auto rows = io::read_timeseries(dir / "timeseries.h5").rows();
  io::CheckpointRotation rot(dir / "checkpoints", 2);
  const auto files = rot.list();
  ASSERT_EQ(files.size(), 2u);
  const auto damage = [](const fs::path& f) {
    std::ofstream(f, std::ios::binary | std::ios::trunc) << "not an HDF5 file";
  };
  // The newest damaged: resume from the one before. The damaged one stays where it is (it
  // may be unreadable only for now) but outside the rotation, so that it does not outrank
  // the new checkpoints (kept by step) and get them pruned.
  damage(files.back());
  s.revolutions = 0.9;
  s.output.checkpoint_interval = 0.13;  // none at the damaged one's step (0.6 revolutions)
  {
    std::vector<std::string> warnings;
    RunObserver obs;
    obs.on_event = [&](const RunEvent& e) {
      if (e.kind == EventKind::kWarning) warnings.push_back(e.message);
    };
    RunDriver d(s, dir, obs);
    ASSERT_FALSE(warnings.empty());
    EXPECT_NE(warnings[0].find("checkpoint skipped"), std::string::npos) << warnings[0];
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  EXPECT_TRUE(fs::exists(files.back()));  // left in place
  const auto now = rot.list();
  ASSERT_EQ(now.size(), 3u);  // the two newest written, and the damaged one beside them
  EXPECT_EQ(now.back(), rot.path_for(final_state(dir, s).step));
  int readable = 0;
  for (const auto& f : now) {
    try {
      io::read_checkpoint(f, s);
      ++readable;
    } catch (const io::FileFormatError&) {
      EXPECT_EQ(f, files.back());
    }
  }
  EXPECT_EQ(readable, 2);
  // None readable: refuse to start afresh, which would truncate the time series.
  const auto rows_now = io::read_timeseries(dir / "timeseries.h5").rows();
  ASSERT_GT(rows_now, rows);
  for (const auto& f : rot.list()) damage(f);
  try {
    RunDriver d(s, dir);
    ADD_FAILURE() << "started over unreadable checkpoints";
  } catch (const io::NoReadableCheckpoint& e) {
    EXPECT_NE(std::string(e.what()).find("none can be read"), std::string::npos) << e.what();
  }
  EXPECT_EQ(io::read_timeseries(dir / "timeseries.h5").rows(), rows_now);
  fs::remove_all(dir);
}

TEST(RunDriver, ASteerIsCheckpointedWhereItTakesEffect) {
  // A crash after a steer resumes from a checkpoint at the steer's own step with the new
  // Omega, so the resumed run turns as the uninterrupted one did (a resume from the checkpoint
  // before would apply the new Omega too early).
  const auto dir = fresh_dir("steer-checkpoint");
  Scene s = tiny();
  s.output.checkpoint_interval = 10;  // no interval checkpoint in the way
  s.output.checkpoints_kept = 5;
  std::int64_t steer_step = -1;
  RunDriver* self = nullptr;
  RunObserver obs;
  obs.on_sample = [&](const Sample& x) {
    if (x.revolutions > 0.25 && steer_step < 0) {
      self->request_omega(0.4);
      steer_step = 0;
    }
  };
  obs.on_event = [&](const RunEvent& e) {
    if (e.kind == EventKind::kMilestone && e.message.starts_with("omega changed"))
      steer_step = e.step;
  };
  RunDriver d(s, dir, obs);
  self = &d;
  ASSERT_EQ(d.run(), RunOutcome::kFinished);
  ASSERT_GT(steer_step, 0);
  io::CheckpointRotation rot(dir / "checkpoints", 5);
  const fs::path at_steer = rot.path_for(steer_step);
  ASSERT_TRUE(fs::exists(at_steer));
  const SimulationState st = io::read_checkpoint_unchecked(at_steer);
  EXPECT_EQ(st.omega, 0.4);
  EXPECT_NE(io::read_checkpoint_scene_toml(at_steer).find("omega = 0.4"), std::string::npos);
  fs::remove_all(dir);
}

TEST(RunDriver, ASteerLostWithItsCheckpointIsReplayedAtItsOwnStep) {
  // The process died while the steer's own checkpoint was being written: the resume comes
  // from the checkpoint before, with the new Omega already requested. Applied at the resume
  // step it turned the drum faster too early; given the steps the event log holds, the run
  // ends with the bits of one that never stopped. Also the message round trip: an Omega that
  // six decimals would round.
  const double w = 0.4123456789012345;
  const Scene s = tiny();  // the steer at the sample at 0.3 revolutions, a checkpoint at 0.25
  const auto steer_at_sample = [&](RunDriver*& self) {
    return [&self, w, done = false](const Sample& x) mutable {
      if (x.revolutions > 0.25 && !done) {
        self->request_omega(w);
        done = true;
      }
    };
  };
  // The reference: steered, never stopped.
  const auto ref_dir = fresh_dir("steer-ref");
  RunDriver* self = nullptr;
  RunObserver ref_obs;
  ref_obs.on_sample = steer_at_sample(self);
  {
    RunDriver d(s, ref_dir, ref_obs);
    self = &d;
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  // Killed at the steer's milestone, before its checkpoint: the child logs what it applied.
  const auto dir = fresh_dir("steer-lost");
  const fs::path log = dir.string() + ".events";
  EXPECT_EXIT(
      {
        std::ofstream out(log);
        RunDriver* me = nullptr;
        RunObserver obs;
        obs.on_sample = steer_at_sample(me);
        obs.on_event = [&](const RunEvent& e) {
          out << e.step << ' ' << e.message << "\n" << std::flush;
          if (omega_change_target(e.message)) std::_Exit(3);
        };
        RunDriver d(s, dir, obs);
        me = &d;
        d.run();
        std::_Exit(0);
      },
      ::testing::ExitedWithCode(3), "");
  std::vector<OmegaChange> applied;
  {
    std::ifstream in(log);
    std::int64_t step = 0;
    for (std::string message; in >> step && std::getline(in >> std::ws, message);)
      if (const auto target = omega_change_target(message)) applied.push_back({step, *target});
  }
  ASSERT_EQ(applied.size(), 1u);
  EXPECT_EQ(applied[0].omega, w);
  Scene steered = s;
  steered.drum.omega = w;  // what grancyld's registry holds: the last Omega asked for
  {
    RunDriver d(steered, dir, {}, applied);
    ASSERT_EQ(d.run(), RunOutcome::kFinished);
  }
  const SimulationState a = final_state(ref_dir, s), b = final_state(dir, steered);
  EXPECT_EQ(a.step, b.step);
  EXPECT_TRUE(same(a.particles.x, b.particles.x) && same(a.particles.vx, b.particles.vx) &&
              same(a.particles.wz, b.particles.wz))
      << "the replayed steer's trajectory differs from the uninterrupted one";
  fs::remove_all(ref_dir);
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(RunDriver, ReplayedSteersStartWithTheOneAtTheCheckpointsStep) {
  // A steer logged at the very step of the checkpoint resumed from (applied "at the resume",
  // or just after an interval checkpoint) sets the Omega to resume at; later ones follow at
  // their steps. It was once dropped whenever a later one was replayed, and the run turned
  // at the checkpoint's Omega until then.
  const auto dir = fresh_dir("steer-at-checkpoint");
  std::int64_t c = 0;
  {
    RunObserver obs;
    RunDriver* self = nullptr;
    obs.on_sample = [&](const Sample& x) {
      if (x.revolutions > 0.3 && self) self->request_pause();
    };
    RunDriver d(tiny(), dir, obs);
    self = &d;
    d.set_checkpoint_on_pause(true);
    ASSERT_EQ(d.run(), RunOutcome::kPaused);
    c = d.step();
  }
  Scene s = tiny();
  s.drum.omega = 0.6;
  std::vector<RunEvent> steers;
  RunObserver obs;
  obs.on_event = [&](const RunEvent& e) {
    if (omega_change_target(e.message)) steers.push_back(e);
  };
  RunDriver d(s, dir, obs, {{c - 50, 0.7}, {c, 0.45}, {c + 100, 0.6}});
  ASSERT_EQ(d.run(), RunOutcome::kFinished);
  ASSERT_EQ(steers.size(), 2u);
  EXPECT_EQ(steers[0].step, c);
  EXPECT_EQ(steers[0].message, "omega changed from 0.5 to 0.45");
  EXPECT_EQ(steers[1].step, c + 100);
  EXPECT_EQ(steers[1].message, "omega changed from 0.45 to 0.6");
  EXPECT_EQ(final_state(dir, s).omega, 0.6);
  fs::remove_all(dir);
}

TEST(RunDriver, MemoryHoldsTheNewestSamplesAndTheFileAllOfThem) {
  // A weeks-long run takes millions of samples: memory keeps the newest 256, the time series
  // every one.
  const auto dir = fresh_dir("many-samples");
  Scene s = tiny();
  s.revolutions = 0.3;
  s.output.sample_interval = 1e-4;  // every step: about 750 samples
  s.output.checkpoint_interval = 10;
  RunDriver d(s, dir);
  ASSERT_EQ(d.run(), RunOutcome::kFinished);
  const auto ts = io::read_timeseries(dir / "timeseries.h5");
  ASSERT_GT(ts.rows(), 256u);
  const auto kept = d.samples_since(0);
  ASSERT_EQ(kept.size(), 256u);
  EXPECT_EQ(kept.front().step, ts.step[ts.rows() - 256]);
  EXPECT_EQ(kept.back().step, ts.step.back());
  fs::remove_all(dir);
}
