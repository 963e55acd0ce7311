// RunManager's workers: each takes a queued run, builds its RunDriver (from the newest
// checkpoint), drives it to its end, a pause or an error, and logs what the engine reports.
#include <pthread.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <utility>

#include "artifacts.hpp"
#include "errors.hpp"
#include "frame_filter.hpp"
#include "grancyl/io/errors.hpp"
#include "run_entry.hpp"
#include "run_outputs.hpp"

namespace grancyl::server {
namespace fs = std::filesystem;

namespace {

// Progress of a driver that is not stepping any more, read outside the manager lock.
struct Readout {
  std::int64_t step = 0;
  double revolutions = 0;
  std::size_t particles = 0;
  std::shared_ptr<const Frame> frame;
  std::string error;
  fs::path checkpoint;
};

Readout read_driver(const RunDriver& d) {
  Readout r;
  r.step = d.step();
  r.revolutions = d.revolutions_done();
  r.particles = d.particle_count();
  r.frame = d.latest_frame();
  r.error = d.last_error();
  r.checkpoint = d.latest_checkpoint();
  return r;
}

// The steers a run applied, oldest first, from its milestones (newest first, as
// latest_events gives them). A steer at a lower step than ones logged before it was taken
// after a rewind (a resume from an older checkpoint, then a live steer): the timeline those
// belonged to was abandoned there, so they go. One that repeats a step and Omega already
// listed is a replay's (worded otherwise, so the log kept it), not a new steer.
std::vector<OmegaChange> applied_steers(const std::vector<EventRecord>& milestones) {
  std::vector<OmegaChange> applied;
  for (auto r = milestones.rbegin(); r != milestones.rend(); ++r) {
    const auto w = omega_change_target(r->message);
    if (!w || std::any_of(applied.begin(), applied.end(),
                          [&](const OmegaChange& c) { return c.step == r->step && c.omega == *w; }))
      continue;
    while (!applied.empty() && applied.back().step > r->step) applied.pop_back();
    applied.push_back({r->step, *w});
  }
  return applied;
}

// Engine events that a deterministic replay from a checkpoint emits again, identically:
// interval, steer and final checkpoints, snapshots, revolution milestones, the steers the
// driver applies again at their steps, the end of the run.
bool replayable(EventType type, const std::string& message) {
  switch (type) {
    case EventType::kCheckpoint:
      return message.ends_with(" (interval)") || message.ends_with(" (finished)") ||
             message.ends_with(" (steer)");
    case EventType::kSnapshot:
    case EventType::kFinished:
      return true;
    case EventType::kMilestone:
      return message.starts_with("revolution ") || omega_change_target(message).has_value();
    default:
      return false;
  }
}

}  // namespace

RunObserver RunManager::make_observer(const std::string& id) {
  RunObserver o;
  o.on_sample = [this, id](const Sample& s) { on_sample(id, s); };
  o.on_event = [this, id](const RunEvent& ev) { on_event(id, ev); };
  return o;
}

void RunManager::on_sample(const std::string& id, const Sample& s) {
  auto shared = std::make_shared<const Sample>(s);  // allocated before the lock
  std::lock_guard lk(mu_);
  Entry& e = find(id);
  e.rec.step = s.step;
  e.rec.revolutions_done = s.revolutions;
  e.psps = s.particle_steps_per_second;
  ++e.sample_version;
  // The newest samples stay in memory for watchers (a replay from an older checkpoint
  // replaces the ones it takes again, as the registry does).
  while (!e.recent.empty() && e.recent.back()->step >= s.step) e.recent.pop_back();
  e.recent.push_back(std::move(shared));
  if (e.recent.size() > kRecentSamples) e.recent.pop_front();
  try {
    registry_.put_sample(id, s);
    registry_.update_run(e.rec);
  } catch (const std::exception& err) {
    spdlog::error("run {}: cannot record sample at step {}: {}", id, s.step, err.what());
  }
  change_cv_.notify_all();
}

void RunManager::on_event(const std::string& id, const RunEvent& ev) {
  std::lock_guard lk(mu_);
  Entry& e = find(id);
  EventRecord r;
  r.type = event_type_of(ev.kind);
  r.step = ev.step;
  r.revolutions = ev.revolutions;
  r.message = ev.message;
  r.state = e.rec.state;
  const fs::path dir = runs_dir_ / id;
  switch (ev.kind) {
    case EventKind::kStarted:
    case EventKind::kResumed:
      // "resumed from <checkpoint path>": clients see the artifact name, not the server's path.
      if (constexpr std::string_view from = "resumed from "; ev.message.starts_with(from)) {
        const std::string name = artifact_name_of(dir, ev.message.substr(from.size()));
        if (!name.empty()) r.message = std::string(from) + name;
      }
      // RunDriver::run() forgets pause requests made before it started; repeat them now that
      // it has (requests after this point reach it directly).
      if (e.driver) {
        if (e.cancel_requested)
          e.driver->request_cancel();
        else if (e.pause_requested || stopping_)
          e.driver->request_pause();
      }
      break;
    case EventKind::kCheckpoint:
    case EventKind::kSnapshot: {
      // The engine reports "<path>" or "<path> (<why>)"; clients see the artifact name.
      std::string path = ev.message, why;
      if (const auto open = path.rfind(" ("); open != std::string::npos && path.ends_with(")")) {
        why = path.substr(open);
        path.resize(open);
      }
      const std::string name = artifact_name_of(dir, path);
      if (!name.empty()) r.message = name + why;
      if (ev.kind == EventKind::kCheckpoint) {
        if (!name.empty()) e.rec.latest_checkpoint = name;
        if (why == " (requested)") ++e.requested_checkpoints;
      }
      break;
    }
    case EventKind::kPaused:
      r.state = (stopping_ && !e.pause_requested) ? RunState::kInterrupted : RunState::kPaused;
      break;
    case EventKind::kFinished:
      r.state = RunState::kFinished;
      break;
    case EventKind::kCancelled:
      r.state = RunState::kCancelled;
      break;
    default:
      break;
  }
  // The replay after a crash repeats what the log already holds: log it once.
  bool repeat = false;
  if (!e.replay.empty() && replayable(r.type, r.message)) {
    auto it = e.replay.find({static_cast<int>(r.type), r.step, r.message});
    if (it != e.replay.end()) {
      e.replay.erase(it);
      repeat = true;
    }
  }
  try {
    if (ev.step > e.rec.step) {
      e.rec.step = ev.step;
      e.rec.revolutions_done = ev.revolutions;
    }
    registry_.update_run(e.rec);
    if (!repeat) e.last_seq = registry_.append_event(id, r).seq;
  } catch (const std::exception& err) {
    spdlog::error("run {}: cannot record event: {}", id, err.what());
  }
  if (ev.kind == EventKind::kError || ev.kind == EventKind::kWarning)
    spdlog::warn("run {}: {}", id, ev.message);
  change_cv_.notify_all();
}

void RunManager::prepare_replay(Entry& e, const RunDriver& d) {
  e.replay.clear();
  const std::int64_t from = d.step();
  // Samples past the checkpoint belong to the attempt that died: the resumed run takes them
  // again (the same ones, bit for bit, unless a steer lands elsewhere), and until it does, or
  // if it is cancelled or fails first, they are not this run's.
  while (!e.recent.empty() && e.recent.back()->step > from) e.recent.pop_back();
  try {
    registry_.delete_samples_after(e.rec.run_id, from);
    for (const EventRecord& r : registry_.events_from_step(e.rec.run_id, from))
      if (replayable(r.type, r.message))
        e.replay.insert({static_cast<int>(r.type), r.step, r.message});
    // A checkpoint written just before a crash may have missed its event; log it now, so the
    // log names every checkpoint the run continued from.
    const fs::path ckpt = d.latest_checkpoint();
    if (!ckpt.empty() && from > 0 &&
        !registry_.has_event(e.rec.run_id, EventType::kCheckpoint, from)) {
      std::string name = artifact_name_of(runs_dir_ / e.rec.run_id, ckpt);
      EventRecord r;
      r.type = EventType::kCheckpoint;
      r.step = from;
      r.revolutions = d.revolutions_done();
      r.message = (name.empty() ? ckpt.filename().string() : name) + " (found on recovery)";
      r.state = e.rec.state;
      e.last_seq = registry_.append_event(e.rec.run_id, r).seq;
    }
  } catch (const std::exception& err) {
    spdlog::error("run {}: cannot read the event log: {}", e.rec.run_id, err.what());
  }
}

void RunManager::worker_loop() {
  // Named, so that top -H, perf and the load test (which pins it) can tell it from the
  // daemon's stream threads: it is the thread that steps the runs.
  pthread_setname_np(pthread_self(), "grancyl-run");
  std::unique_lock lk(mu_);
  for (;;) {
    work_cv_.wait(lk, [&] { return stopping_ || !queue_.empty(); });
    if (stopping_) return;
    const std::string id = queue_.front();
    queue_.pop_front();
    Entry& e = find(id);
    if (e.rec.started_ms == 0) e.rec.started_ms = now_ms();
    set_state(e, RunState::kRunning);
    std::shared_ptr<RunDriver> d = e.driver;
    if (!d) {
      e.constructing = true;
      // A steer recorded in the registry outlives a restart: the driver applies the steers
      // the event log shows applied after its checkpoint again at their own steps, and the
      // last Omega asked for (not applied yet) at the resume; nothing the checkpoint holds.
      Scene scene = e.scene;
      scene.drum.omega = e.rec.omega;
      const std::vector<OmegaChange> applied =
          applied_steers(registry_.latest_events(id, EventType::kMilestone, -1));
      const int threads = e.rec.threads;
      const std::optional<std::string> damaged = std::exchange(e.damaged_output, std::nullopt);
      lk.unlock();
      std::string error;
      // A write failed for want of space or permission, or no checkpoint can be read now:
      // paused, not failed.
      bool environment = false;
      std::vector<std::string> set_aside;
      discard_outputs_without_checkpoint(runs_dir_ / id);
      // A file the last write damaged: moved aside, what still reads copied into a new one
      // (should that fail, the driver's own resume sets it aside if it cannot reopen it).
      if (damaged)
        if (auto aside = set_aside_damaged_output(runs_dir_ / id, runs_dir_ / id / *damaged))
          set_aside.push_back(*aside);
      for (int attempt = 0; !d && attempt < 3; ++attempt) {
        try {
          // Resumes from the newest valid checkpoint in the run directory, if there is one.
          d = std::make_shared<RunDriver>(scene, runs_dir_ / id, make_observer(id), applied);
          d->set_checkpoint_on_pause(true);
          d->set_threads(threads);
        } catch (const io::FileUnavailable& err) {
          // Another process holds an output open (a reader without SWMR): not damaged, and
          // not this run's fault; ResumeRun continues it once that reader lets go.
          error = err.what();
          environment = true;
          break;
        } catch (const io::FileFormatError& err) {
          error = err.what();
          if (auto aside = set_aside_damaged_output(runs_dir_ / id, err.file()))
            set_aside.push_back(*aside + ": " + error);
          else
            break;
        } catch (const io::WriteError& err) {
          error = err.what();
          // A full disk or a permission problem is not the file's fault: leave it in place.
          if (io::environment_error(error)) {
            environment = true;
            break;
          }
          if (auto aside = set_aside_damaged_output(runs_dir_ / id, err.file()))
            set_aside.push_back(*aside + ": " + error);
          else
            break;
        } catch (const io::NoReadableCheckpoint& err) {
          // Not the run's fault for good: once a checkpoint is restored (or readable again)
          // ResumeRun continues it.
          error = err.what();
          environment = true;
          break;
        } catch (const std::exception& err) {
          error = err.what();
          break;
        }
      }
      lk.lock();
      e.constructing = false;
      if (!d) {
        e.rec.last_error = error;
        for (const std::string& why : set_aside) log_event(e, EventType::kWarning, why);
        // What was asked of the driver that never came goes with it: a steer is in rec.omega
        // already (the next driver starts there; applied again it would turn the drum back to
        // an older Omega), a checkpoint or a pause has nothing to do, and a cancel ends it.
        e.pending_omega.reset();
        e.checkpoint_requested = false;
        e.pause_requested = false;
        if (std::exchange(e.cancel_requested, false)) {
          set_state(e, RunState::kCancelled);
          log_event(e, EventType::kCancelled,
                    "cancelled before running (it could not start: " + error + ")");
          continue;
        }
        if (environment) {
          // As for a write that fails while the run steps: paused, for the operator to make
          // room and resume.
          log_event(e, EventType::kError,
                    "cannot start: " + error + "; paused, ResumeRun tries again");
          set_state(e, RunState::kPaused);
          spdlog::error("run {}: cannot start, paused: {}", id, error);
          continue;
        }
        log_event(e, EventType::kError, "cannot start: " + error);
        set_state(e, RunState::kFailed);
        spdlog::error("run {}: cannot start: {}", id, error);
        continue;
      }
      e.driver = d;
      // Running again: an error that paused or stopped it is history (the event log keeps it),
      // so RunInfo.last_error no longer shows it on a run that goes on or finishes.
      e.rec.last_error.clear();
      e.rec.particle_count = static_cast<std::int64_t>(d->particle_count());
      for (const std::string& why : set_aside) {
        log_event(e, EventType::kWarning, why);
        spdlog::warn("run {}: {}", id, why);
      }
      prepare_replay(e, *d);
    }
    // Requests that arrived while the driver was being built. Pause requests are repeated by
    // on_event when run() announces itself (run() clears earlier ones).
    // A steer is handed on under the lock, so that a SetOmega just after it (which goes to
    // the driver itself, under the lock as well) cannot be overwritten by the older value.
    const bool cancel = e.cancel_requested;
    const bool checkpoint = std::exchange(e.checkpoint_requested, false);
    if (const auto omega = std::exchange(e.pending_omega, std::nullopt)) d->request_omega(*omega);
    lk.unlock();

    if (checkpoint) d->request_checkpoint();
    if (cancel) d->request_cancel();
    spdlog::info("run {}: stepping ({} particles)", id, d->particle_count());
    const RunOutcome outcome = d->run();
    Readout r = read_driver(*d);
    if (outcome == RunOutcome::kFinished && !r.frame && !r.checkpoint.empty()) {
      try {
        r.frame = frame_from_checkpoint(r.checkpoint);
      } catch (const std::exception& err) {
        spdlog::error("run {}: cannot read the final checkpoint {}: {}", id, r.checkpoint.string(),
                      err.what());
      }
    }
    std::string digest;
    if (outcome == RunOutcome::kFinished && r.frame) digest = frame_digest(*r.frame);

    lk.lock();
    e.rec.step = r.step;
    e.rec.revolutions_done = r.revolutions;
    e.rec.particle_count = static_cast<std::int64_t>(r.particles);
    if (!r.checkpoint.empty()) {
      const std::string name = artifact_name_of(runs_dir_ / id, r.checkpoint);
      if (!name.empty()) e.rec.latest_checkpoint = name;
    }
    std::shared_ptr<RunDriver> release;  // destroyed after the lock is dropped
    RunOutcome effective = outcome;
    if (outcome == RunOutcome::kPaused && e.cancel_requested) effective = RunOutcome::kCancelled;
    switch (effective) {
      case RunOutcome::kFinished:
        e.final_frame = r.frame;
        e.rec.final_digest = digest;
        release = std::move(e.driver);
        set_state(e, RunState::kFinished);
        spdlog::info("run {}: finished at step {} ({:.3f} revolutions)", id, r.step, r.revolutions);
        break;
      case RunOutcome::kPaused:
        if (!r.error.empty()) {
          // A failed write (disk full, unwritable directory, a damaged file) paused the run.
          // The write may have left an output file half-appended, and the driver's writers
          // with it: drop the driver, so that the run continues from the newest checkpoint
          // and reopens (or sets aside) the files, as after a restart.
          e.rec.last_error = r.error;
          e.final_frame = r.frame;  // still shown to snapshot streams while paused
          release = std::move(e.driver);
          // An output file that is damaged (not a full disk or a permission problem) is set
          // aside and the run goes on by itself; anything else waits for the operator.
          if (!e.pause_requested && !stopping_ && e.damaged_retries < 3) {
            if (auto name = damaged_output_named(r.error, runs_dir_ / id)) {
              // The old driver goes first, under the lock (a rare path): it closes its handles
              // on the files before they are moved, and no other worker can build the new
              // driver while this process still has timeseries.h5 open for writing (HDF5
              // refuses a second open of a file with other flags in the same process). The
              // worker that builds the next driver sets the file aside and salvages it.
              d.reset();
              release.reset();
              // Kept until a worker builds the run's next driver, however that comes (this
              // requeue, or ResumeRun after a pause) or the run is cancelled (CancelRun sets
              // the file aside then); a daemon restart forgets it (the resume then sets the file
              // aside if it cannot reopen it, or meets the damage at its next write and comes here
              // again).
              e.damaged_output = *name;
              ++e.damaged_retries;
              try {
                enqueue(e);
                break;
              } catch (const ServiceError&) {
                // queue full: pause for the operator below
              }
            }
          }
          log_event(e, EventType::kWarning,
                    "paused by a failed write; ResumeRun continues from the newest checkpoint");
        }
        if (e.pause_requested || !stopping_) {
          e.pause_requested = false;
          set_state(e, RunState::kPaused);
          spdlog::info("run {}: paused at step {}", id, r.step);
        } else {
          // Daemon shutdown: resumes on the next start. The driver goes with the daemon.
          if (e.driver) release = std::move(e.driver);
          set_state(e, RunState::kInterrupted);
          log_event(e, EventType::kInterrupted, "daemon shutting down; resumes on restart");
          spdlog::info("run {}: interrupted at step {}", id, r.step);
        }
        break;
      case RunOutcome::kCancelled:
        e.final_frame = r.frame;
        release = std::move(e.driver);
        set_state(e, RunState::kCancelled);
        spdlog::info("run {}: cancelled at step {}", id, r.step);
        break;
      case RunOutcome::kFailed:
        e.final_frame = r.frame;
        e.rec.last_error = r.error.empty() ? "engine failure" : r.error;
        release = std::move(e.driver);
        set_state(e, RunState::kFailed);
        spdlog::error("run {}: failed at step {}: {}", id, r.step, e.rec.last_error);
        break;
    }
    e.cancel_requested = false;
    d.reset();
    lk.unlock();
    release.reset();
    lk.lock();
  }
}

}  // namespace grancyl::server
