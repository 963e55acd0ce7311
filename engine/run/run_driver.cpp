#include "grancyl/run/run_driver.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <limits>
#include <numbers>

#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/engine_frame.hpp"
#include "grancyl/io/errors.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/io/timeseries.hpp"
#include "grancyl/observables.hpp"
#include "grancyl/run/initial_file.hpp"
#include "grancyl/run/output_sizes.hpp"
#include "grancyl/scene_file.hpp"
#include "grancyl/simulation.hpp"

namespace grancyl {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

}  // namespace

struct RunDriver::Impl {
  Scene scene;
  std::string scene_toml;
  fs::path dir;
  RunObserver observer;
  std::unique_ptr<Simulation> sim;
  std::unique_ptr<io::CheckpointRotation> rotation;
  std::unique_ptr<io::TimeSeriesWriter> series;
  std::unique_ptr<io::H5mdWriter> snapshots;
  bool resumed = false;
  bool started = false;
  bool checkpoint_on_pause = true;
  int threads = 0;
  std::int64_t sample_count = 0;
  std::int64_t snapshot_phase = 0;  // frames at samples phase + j k (k = snapshot_every)
  // Step and sample count of the last checkpoint written: the end of a run does not write (and
  // log) the same checkpoint again when an interval one has just been written there.
  std::int64_t checkpointed_step = -1, checkpointed_samples = -1;
  std::optional<std::int64_t> checkpoint_samples;  // the resumed checkpoint's count, if stored
  std::int64_t steer_checkpoint_at = -1;           // sample_count when a steer last wrote one

  std::atomic<bool> want_pause{false}, want_cancel{false};
  // Checkpoint requests are numbered: a request is served by the first checkpoint written
  // after it, which a waiter can tell from one that was already being written.
  std::atomic<std::uint64_t> checkpoint_requests{0}, checkpoints_served{0};
  std::atomic<bool> want_omega{false};
  std::atomic<double> new_omega{0.0};
  std::vector<OmegaChange> replay;  // steers to apply again at their steps (a resume)
  std::size_t replayed = 0;
  std::atomic<std::int64_t> step{0};
  std::atomic<double> revolutions{0.0}, throughput{0.0};

  mutable std::mutex mutex;  // guards the members below
  std::shared_ptr<const Frame> frame;
  // The newest kRecentSamples samples (timeseries.h5 has them all): a weeks-long run's history
  // with its profiles would otherwise grow without bound in memory (profiles may be 10^5 wide).
  static constexpr std::size_t kRecentSamples = 256;
  std::deque<Sample> samples;
  void remember(Sample s) {  // mutex held, or before run() starts
    samples.push_back(std::move(s));
    if (samples.size() > kRecentSamples) samples.pop_front();
  }
  std::string error;
  fs::path last_checkpoint;

  Clock::time_point last_sample_clock;
  std::int64_t last_sample_step = 0;

  // The progress readings at the step reached; run() updates them after each batch of steps,
  // and a failure inside a batch must not leave them at its start.
  void record_position() {
    step = sim->step_count();
    revolutions = sim->revolutions();
  }
  void emit(EventKind kind, std::string message) {
    if (observer.on_event)
      observer.on_event(
          {kind, sim ? sim->step_count() : 0, sim ? sim->revolutions() : 0.0, std::move(message)});
  }
  void open_outputs();
  void take_sample();
  void write_checkpoint(const char* why, std::uint64_t serves = 0);
  double planned_phase() const { return scene.revolutions * kTwoPi; }
};

void RunDriver::Impl::open_outputs() {
  const int slices = axial_slice_count(scene.drum.length, scene.output.axial_bin);
  std::optional<std::int64_t> resume_step;
  // A fresh run also truncates rows left by an earlier attempt that never checkpointed, its
  // step-0 row included (the fresh run writes its own).
  resume_step = resumed ? sim->step_count() : -1;
  bool counted = false;
  if (resumed && fs::exists(dir / "timeseries.h5")) {
    // Samples before the restart point stay available to watchers.
    try {
      const auto ts = io::read_timeseries(dir / "timeseries.h5");
      for (std::size_t r = 0; r < ts.rows(); ++r)
        if (ts.step[r] <= *resume_step) {
          remember(ts.sample(r));
          ++sample_count;
        }
      counted = true;
    } catch (const std::exception& e) {
      emit(EventKind::kWarning, std::string("earlier samples unreadable: ") + e.what());
    }
  }
  if (resumed && checkpoint_samples) {
    // The checkpoint's own count: what the run had taken at this step, whatever the time
    // series still holds (a row past it, or none), so the snapshots (every k-th sample) and
    // the end of the run go on as in a run that never stopped.
    sample_count = *checkpoint_samples;
  } else if (resumed && !counted) {
    // No rows to count and an older checkpoint without the count: the samples taken follow
    // from the phase reached (one at t = 0, then one at each multiple of the interval, as
    // run() schedules them; an end-of-plan sample off that grid is missed).
    const double sample_phase = scene.output.sample_interval * kTwoPi;
    sample_count =
        static_cast<std::int64_t>(std::floor(sim->revolutions() * kTwoPi / sample_phase)) + 1;
  }
  io::ProfileGeometry geometry;  // slices of L / n (axial_slice_count), bins of radial_bin
  geometry.drum_length = scene.drum.length;
  geometry.slice_width = scene.drum.length / slices;
  geometry.bin_depth = scene.output.radial_bin;
  series = std::make_unique<io::TimeSeriesWriter>(dir / "timeseries.h5", slices,
                                                  radial_bin_count(scene), resume_step, geometry);
  if (!series->recovery_note().empty()) emit(EventKind::kWarning, series->recovery_note());
  if (scene.output.snapshot_every > 0) {
    io::H5mdOptions opt;
    opt.deflate = 1;
    opt.author = scene.output.author;
    snapshots = std::make_unique<io::H5mdWriter>(
        io::H5mdWriter::resume(dir / "snapshots.h5", *resume_step, scene, opt, scene_toml));
    if (!snapshots->recovery_note().empty()) emit(EventKind::kWarning, snapshots->recovery_note());
    // Builds before 2026-12-22 took frames at the k-th, 2k-th, ... sample (0-based k - 1,
    // 2k - 1), not at 0, k, 2k: a run of theirs keeps its spacing when this build resumes it,
    // rather than leave a gap and shift mid-file. Such a file's first frame is past step 0.
    const auto first = snapshots->first_frame_step();
    if (resumed && first && *first > 0) snapshot_phase = scene.output.snapshot_every - 1;
  }
}

void RunDriver::Impl::take_sample() {
  const auto& p = sim->particles();
  const ConfigView view{
      p.x, p.y, p.z, p.diameter, p.species, scene.drum.diameter, scene.drum.length, scene.fill.b};
  Sample s;
  s.step = sim->step_count();
  s.time = sim->time();
  s.revolutions = sim->revolutions();
  s.s_a = axial_segregation(view, scene.output.axial_bin);
  s.s_r = radial_segregation(view);
  s.kinetic_energy =
      sim->kinetic_energy() / static_cast<double>(std::max<std::size_t>(1, p.size()));
  s.axial_profile = axial_profile(view, scene.output.axial_bin);
  s.radial_profile = radial_profile(view, scene.output.radial_bin);
  s.bands = count_bands(s.axial_profile, 2, kBandThreshold,
                        scene.drum.periodic ? AxialEnds::periodic : AxialEnds::capped);
  // Never let a non-finite value reach the files: treat it as the blow-up it is.
  if (!std::isfinite(s.s_a) || !std::isfinite(s.s_r) || !std::isfinite(s.kinetic_energy))
    throw SimulationError("non-finite observables at step " + std::to_string(s.step) + " (S_a " +
                              std::to_string(s.s_a) + ", S_r " + std::to_string(s.s_r) + ", KE " +
                              std::to_string(s.kinetic_energy) + "); nothing was written",
                          s.step, 0, NAN);
  const auto now = Clock::now();
  const double sec = std::chrono::duration<double>(now - last_sample_clock).count();
  if (sec > 0 && s.step > last_sample_step)
    s.particle_steps_per_second =
        static_cast<double>(s.step - last_sample_step) * static_cast<double>(p.size()) / sec;
  last_sample_clock = now;
  last_sample_step = s.step;
  throughput.store(s.particle_steps_per_second);
  series->append(s);
  auto f = std::make_shared<Frame>(
      io::make_frame(p, s.step, s.time, s.revolutions, sim->diameter_scale()));
  // Frames at samples 0, k, 2k, ... (k = snapshot_every): the start, then every k-th sample, so
  // that a run whose length is a multiple of k samples ends on a frame too.
  const std::int64_t index = sample_count++;
  if (snapshots && (index - snapshot_phase) % scene.output.snapshot_every == 0) {
    snapshots->write(*f);
    emit(EventKind::kSnapshot, (dir / "snapshots.h5").string());
  }
  {
    std::lock_guard lock(mutex);
    frame = std::move(f);
    remember(s);
  }
  if (observer.on_sample) observer.on_sample(s);
}

void RunDriver::Impl::write_checkpoint(const char* why, std::uint64_t serves) {
  // The rows and frames up to this step must be on disk before a checkpoint says they are:
  // a resume from it never writes them again (a power loss would otherwise lose them).
  series->sync();
  if (snapshots) snapshots->sync();
  const fs::path file = rotation->write(sim->save_state(), scene, scene_toml, sample_count);
  rotation->prune();
  checkpointed_step = sim->step_count();
  checkpointed_samples = sample_count;
  {
    std::lock_guard lock(mutex);
    last_checkpoint = file;
  }
  if (serves > 0) checkpoints_served = serves;  // written: before the event that announces it
  emit(EventKind::kCheckpoint, file.string() + " (" + why + ")");
}

std::string omega_change_message(double from, double to) {
  const auto shortest = [](double v) {
    char buf[32];
    return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
  };
  return "omega changed from " + shortest(from) + " to " + shortest(to);
}

std::optional<double> omega_change_target(std::string_view message) {
  constexpr std::string_view head = "omega changed from ";
  if (!message.starts_with(head)) return std::nullopt;
  const auto to = message.find(" to ", head.size());
  if (to == std::string_view::npos) return std::nullopt;
  const std::string_view rest = message.substr(to + 4);
  double v = 0;
  const auto r = std::from_chars(rest.data(), rest.data() + rest.size(), v);
  if (r.ec != std::errc() || (r.ptr != rest.data() + rest.size() && *r.ptr != ' '))
    return std::nullopt;
  return v;
}

RunDriver::RunDriver(const Scene& scene, fs::path run_dir, RunObserver observer,
                     std::vector<OmegaChange> applied)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  bool omega_changed = false;
  m.scene = scene;
  m.dir = std::move(run_dir);
  m.observer = std::move(observer);
  if (scene.drum.omega == 0.0)
    throw std::invalid_argument(
        "drum.omega = 0: run length is measured in revolutions; "
        "give the drum a non-zero angular velocity");
  fs::create_directories(m.dir);
  m.scene_toml = scene_to_toml(scene);
  m.rotation = std::make_unique<io::CheckpointRotation>(m.dir / "checkpoints",
                                                        scene.output.checkpoints_kept);
  const auto present = m.rotation->list();
  auto found = m.rotation->newest_readable(scene);
  if (!found && !present.empty()) {
    // Starting afresh would truncate the time series and snapshots the checkpoints belong
    // to: weeks of rows. Refuse, and say what to move for a deliberate fresh start.
    std::string why;
    try {
      io::read_checkpoint(present.back(), scene);
    } catch (const std::exception& e) {
      why = e.what();
    }
    throw io::NoReadableCheckpoint(
        std::to_string(present.size()) + " checkpoint file(s) in checkpoints/ but none can be " +
        "read (the newest: " + why +
        "); not starting afresh over this run's time series and snapshots. Restore a "
        "checkpoint (or its permissions), or move checkpoints/, timeseries.h5 and snapshots.h5 "
        "aside to start over");
  }
  if (found) {
    m.sim = std::make_unique<Simulation>(scene, std::move(found->state));
    m.resumed = true;
    m.last_checkpoint = found->file;
    m.checkpoint_samples = io::read_checkpoint_info(found->file).samples_taken;
    // Unreadable checkpoints newer than the one resumed from would outrank the new ones in
    // the rotation (kept by step) and get them pruned: the rotation leaves them out.
    for (std::size_t k = 0; k < found->skipped.size(); ++k) {
      m.rotation->ignore(found->skipped_files[k]);
      m.emit(EventKind::kWarning,
             "checkpoint skipped: " + found->skipped[k] +
                 "; left in place, outside the rotation (not pruned, not counted)");
    }
    // Steers at this checkpoint's step set the Omega to resume at (the last wins; the
    // checkpoint may hold it already); later ones are applied again at their steps. Omega is
    // the one setting that may change across a restart (the checkpoint does not refuse it):
    // the scene's (grancyld: the last Omega asked for; `grancyl run`: the edited file's) is
    // a steer at the resume step, or after the last replayed one when there are any.
    double resume_omega = m.sim->omega();
    for (const OmegaChange& c : applied) {
      if (c.step == m.sim->step_count()) resume_omega = c.omega;
      if (c.step > m.sim->step_count()) m.replay.push_back(c);
    }
    // A logged steer replayed here says what it said then (the daemon drops the repeat);
    // the scene's Omega over it is a new steer at the resume.
    std::string why;
    if (m.replay.empty() && scene.drum.omega != resume_omega) {
      resume_omega = scene.drum.omega;
      why = " at the resume (the checkpoint's to the scene's)";
    } else if (!m.replay.empty() && m.replay.back().omega != scene.drum.omega) {
      m.replay.push_back({m.replay.back().step, scene.drum.omega});
    }
    omega_changed = m.sim->omega() != resume_omega;
    if (omega_changed) {
      m.emit(EventKind::kMilestone, omega_change_message(m.sim->omega(), resume_omega) + why);
      m.sim->set_omega(resume_omega);
    }
  } else if (scene.fill.initial == InitialState::kFromFile) {
    m.sim = std::make_unique<Simulation>(scene_with_particles_from_file(scene));
  } else {
    m.sim = std::make_unique<Simulation>(scene);
  }
  m.step = m.sim->step_count();
  m.revolutions = m.sim->revolutions();
  m.open_outputs();
  // Only a scene the run goes on with replaces scene.toml: a resume refused above (another
  // physics setting, other profile slices) leaves the directory's own.
  {
    std::ofstream out(m.dir / "scene.toml");
    out << m.scene_toml;
  }
  // Resumed as the checkpoint left it (same Omega): that checkpoint stands for this step, as
  // in a run that never stopped, and the end of the run does not write it again.
  if (m.resumed && !omega_changed) {
    m.checkpointed_step = m.sim->step_count();
    m.checkpointed_samples = m.sample_count;
  }
}

RunDriver::~RunDriver() = default;

RunOutcome RunDriver::run() {
  auto& m = *impl_;
  auto& sim = *m.sim;
  m.emit(m.started || m.resumed ? EventKind::kResumed : EventKind::kStarted,
         m.resumed && !m.started ? "resumed from " + m.last_checkpoint.string() : "");
  m.started = true;
  m.last_sample_clock = Clock::now();
  m.last_sample_step = sim.step_count();
  const double sample_phase = m.scene.output.sample_interval * kTwoPi;
  const double ckpt_phase = m.scene.output.checkpoint_interval * kTwoPi;
  auto next_multiple = [](double phase, double every) {
    return (std::floor(phase / every) + 1.0) * every;
  };
  double next_sample = next_multiple(sim.revolutions() * kTwoPi, sample_phase);
  double next_ckpt = next_multiple(sim.revolutions() * kTwoPi, ckpt_phase);
  double next_milestone = std::floor(sim.revolutions() / 10.0 + 1.0) * 10.0;
  try {
    if (sim.step_count() == 0 && m.sample_count == 0) m.take_sample();  // the t = 0 column
    while (sim.revolutions() * kTwoPi < m.planned_phase()) {
      if (m.want_cancel.exchange(false)) {
        m.emit(EventKind::kCancelled,
               "cancelled at revolution " + std::to_string(sim.revolutions()));
        return RunOutcome::kCancelled;
      }
      // A replayed steer due at this step goes the way of a live one (milestone, checkpoint);
      // a live steer outranks it, and the replay of every older one not yet reached.
      std::optional<double> due;
      for (; m.replayed < m.replay.size() && m.replay[m.replayed].step <= sim.step_count();
           ++m.replayed)
        due = m.replay[m.replayed].omega;
      const auto apply_steer = [&] {
        double w = 0;
        if (m.want_omega.exchange(false)) {
          w = m.new_omega.load();
          m.replayed = m.replay.size();
        } else if (due) {
          w = *due;
        } else {
          return false;
        }
        due.reset();
        m.emit(EventKind::kMilestone, omega_change_message(sim.omega(), w));
        sim.set_omega(w);
        m.scene.drum.omega = w;
        m.scene_toml = scene_to_toml(m.scene);  // what the checkpoints store from now on
        return true;
      };
      // A checkpoint at the steer: a resume after a crash then turns at the new Omega from
      // this step on, as the uninterrupted run did, not from the checkpoint before it. At most
      // one per sample interval (a slider sends many): later ones in it are exact only up to
      // that interval after a crash.
      if (apply_steer() && !m.want_pause.load() && m.sample_count != m.steer_checkpoint_at) {
        m.write_checkpoint("steer");
        m.steer_checkpoint_at = m.sample_count;
      }
      if (const auto asked = m.checkpoint_requests.load(); asked > m.checkpoints_served.load())
        m.write_checkpoint("requested", asked);
      if (m.want_pause.exchange(false)) {
        apply_steer();  // a steer that came with the pause belongs in its checkpoint
        if (m.checkpoint_on_pause) m.write_checkpoint("pause");
        m.emit(EventKind::kPaused, "");
        return RunOutcome::kPaused;
      }
      // Steps between control checks: at most 64, never past the next sample.
      const std::int64_t next_steer = m.replayed < m.replay.size()
                                          ? m.replay[m.replayed].step
                                          : std::numeric_limits<std::int64_t>::max();
      for (int k = 0; k < 64 && sim.step_count() < next_steer; ++k) {
        sim.step();
        const double phase = sim.revolutions() * kTwoPi;
        if (phase >= next_sample || phase >= m.planned_phase()) break;
      }
      m.step = sim.step_count();
      m.revolutions = sim.revolutions();
      const double phase = sim.revolutions() * kTwoPi;
      if (phase >= next_sample) {
        m.take_sample();
        next_sample = next_multiple(phase, sample_phase);
      }
      // The milestone before the checkpoint of the same step: a resume counts milestones on
      // from its checkpoint, so one logged after it would be lost to a crash in between (and
      // one logged twice is dropped by the daemon's replay filter).
      if (sim.revolutions() >= next_milestone) {
        m.emit(EventKind::kMilestone,
               "revolution " + std::to_string(static_cast<long>(next_milestone)));
        next_milestone += 10.0;
      }
      if (phase >= next_ckpt) {
        m.write_checkpoint("interval");
        next_ckpt = next_multiple(phase, ckpt_phase);
      }
    }
    if (m.samples.empty() || m.samples.back().step != sim.step_count()) m.take_sample();
    if (m.checkpointed_step != sim.step_count() || m.checkpointed_samples != m.sample_count) {
      m.write_checkpoint("finished");
    } else {
      // The checkpoint of this step is written already; the outputs are flushed to disk all
      // the same, so that a failing write shows here as it would in that checkpoint's sync.
      m.series->sync();
      if (m.snapshots) m.snapshots->sync();
    }
    if (m.snapshots) m.snapshots->close();
    m.series->close();
    m.emit(EventKind::kFinished, "finished " + std::to_string(sim.revolutions()) + " revolutions");
    return RunOutcome::kFinished;
  } catch (const SimulationError& e) {
    m.record_position();
    {
      std::lock_guard lock(m.mutex);
      m.error = e.what();
    }
    m.emit(EventKind::kError, e.what());
    return RunOutcome::kFailed;
  } catch (const io::WriteError& e) {
    // Disk full or unwritable: the state is still in memory and the previous checkpoint is
    // intact; pause so the operator can make room and resume.
    m.record_position();
    {
      std::lock_guard lock(m.mutex);
      m.error = e.what();
    }
    m.emit(EventKind::kError, std::string("write failed, run paused: ") + e.what());
    return RunOutcome::kPaused;
  } catch (const std::exception& e) {
    m.record_position();
    {
      std::lock_guard lock(m.mutex);
      m.error = e.what();
    }
    m.emit(EventKind::kError, e.what());
    return RunOutcome::kFailed;
  }
}

void RunDriver::request_pause() {
  impl_->want_pause = true;
}
void RunDriver::request_cancel() {
  impl_->want_cancel = true;
}
std::uint64_t RunDriver::request_checkpoint() {
  return ++impl_->checkpoint_requests;
}
std::uint64_t RunDriver::checkpoints_served() const {
  return impl_->checkpoints_served.load();
}
void RunDriver::request_omega(double omega) {
  impl_->new_omega = omega;
  impl_->want_omega = true;
}
std::int64_t RunDriver::step() const {
  return impl_->step.load();
}
double RunDriver::revolutions_done() const {
  return impl_->revolutions.load();
}
double RunDriver::revolutions_planned() const {
  return impl_->scene.revolutions;
}
double RunDriver::particle_steps_per_second() const {
  return impl_->throughput.load();
}
std::shared_ptr<const Frame> RunDriver::latest_frame() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->frame;
}
std::vector<Sample> RunDriver::samples_since(std::int64_t step) const {
  std::lock_guard lock(impl_->mutex);
  std::vector<Sample> out;
  for (const auto& s : impl_->samples)
    if (s.step >= step) out.push_back(s);
  return out;
}
std::string RunDriver::last_error() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->error;
}
fs::path RunDriver::run_dir() const {
  return impl_->dir;
}
fs::path RunDriver::latest_checkpoint() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->last_checkpoint;
}
std::size_t RunDriver::particle_count() const {
  return impl_->sim->particles().size();
}
void RunDriver::set_checkpoint_on_pause(bool v) {
  impl_->checkpoint_on_pause = v;
}
void RunDriver::set_threads(int threads) {
  impl_->threads = threads;
  impl_->sim->set_threads(threads);
}

}  // namespace grancyl
