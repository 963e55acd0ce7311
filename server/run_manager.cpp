#include "run_manager.hpp"

#include <pthread.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <tuple>

#include "artifacts.hpp"
#include "errors.hpp"
#include "frame_filter.hpp"
#include "grancyl/fill.hpp"
#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/engine_frame.hpp"
#include "grancyl/io/errors.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/scene_file.hpp"
#include "ids.hpp"

namespace grancyl::server {
namespace fs = std::filesystem;

// Mutable state of one run; guarded by RunManager::mu_.
struct RunManager::Entry {
  RunRecord rec;
  Scene scene;
  std::shared_ptr<RunDriver> driver;  // live (running or paused in memory); null otherwise
  bool constructing = false;          // a worker is building the driver
  bool pause_requested = false;       // a client asked for the pause in progress
  bool cancel_requested = false;
  bool checkpoint_requested = false;  // asked while the driver was being built
  std::optional<double> pending_omega;
  // The state when the driver let go (finished, paused, ...); after a daemon restart, read
  // back from the newest checkpoint the first time a stream asks (hence mutable: a cache).
  mutable std::shared_ptr<const Frame> final_frame;
  std::uint64_t sample_version = 0;
  std::int64_t last_seq = 0;
  std::int64_t requested_checkpoints = 0;  // checkpoints written for CheckpointRun here
  double psps = 0;
  // Deterministic engine events already in the log at or after the step the driver resumed
  // from: the replay after a crash emits them again, and they are not logged twice.
  std::multiset<std::tuple<int, std::int64_t, std::string>> replay;
  // The newest samples, contiguous, oldest first. Shared and immutable, so that a watcher
  // takes pointers under the lock and copies (profiles and all) after it.
  std::deque<std::shared_ptr<const Sample>> recent;
  int damaged_retries = 0;  // damaged output files set aside by this process
};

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

// Planned steps of a scene: revolutions / (|omega| dt / 2 pi), rounded up.
long double planned_steps(double revolutions, double omega, double dt) {
  if (omega == 0 || dt <= 0) return std::numeric_limits<long double>::infinity();  // never ends
  return std::ceil(static_cast<long double>(revolutions) * 2 * std::numbers::pi_v<long double> /
                   (std::abs(static_cast<long double>(omega)) * dt));
}

// A Frame of the state in a checkpoint (a run that finished right after a restart has taken
// no sample of its own).
std::shared_ptr<const Frame> frame_from_checkpoint(const fs::path& file) {
  const SimulationState st = io::read_checkpoint_unchecked(file);
  return std::make_shared<Frame>(
      io::make_frame(st.particles, st.step, st.time, st.phase / (2 * std::numbers::pi)));
}

// A run without a checkpoint starts again from step 0. Whatever an earlier attempt that was
// killed before its first checkpoint appended to the time series and the snapshots must go,
// or its rows at step 0 would stay in front of the new ones.
void discard_outputs_without_checkpoint(const fs::path& dir) {
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(dir / "checkpoints", ec)) {
    const std::string name = f.path().filename().string();
    if (name.starts_with("ckpt-") && name.ends_with(".h5")) return;
  }
  for (const char* name : {"timeseries.h5", "snapshots.h5", "snapshots.h5.xmf"}) {
    if (fs::remove(dir / name, ec))
      spdlog::info("{}: removed {} of an attempt without a checkpoint", dir.string(), name);
  }
}

// An output file a crash left damaged, so that RunDriver cannot reopen it, is moved to
// "<file>.damaged" (or .damaged.2, ...: io::damaged_name, as the time series writer does) and the
// run continues with a new one; checkpoints and the scene are never touched. Returns what was done,
// or nullopt if `file` is not such an output.
std::optional<std::string> set_aside_damaged_output(const fs::path& dir, const fs::path& file) {
  const std::string name = file.filename().string();
  if (file.parent_path().lexically_normal() != dir.lexically_normal() ||
      (name != "snapshots.h5" && name != "timeseries.h5"))
    return std::nullopt;
  std::error_code ec;
  const fs::path aside = io::damaged_name(file);
  fs::rename(file, aside, ec);
  if (ec) return std::nullopt;
  fs::remove(fs::path(file.string() + ".xmf"), ec);
  return name + " is damaged (most likely by a daemon that stopped mid-write); moved to " +
         aside.filename().string() +
         " (the frames and rows written before are in it), continuing with a new file";
}

// A write error of the environment (space, permissions, the device) rather than of a file.
bool environment_error(const std::string& error) {
  for (const char* env : {"disk full", "No space left", "Permission denied",
                          "Read-only file system", "Disk quota exceeded", "Input/output error"})
    if (error.find(env) != std::string::npos) return true;
  return false;
}

// The output file ("snapshots.h5", "timeseries.h5") a RunDriver write error names, if the
// error is the file's own (damage) rather than the environment's (space, permissions).
std::optional<std::string> damaged_output_named(const std::string& error, const fs::path& dir) {
  if (environment_error(error)) return std::nullopt;
  for (const char* name : {"snapshots.h5", "timeseries.h5"})
    if (error.find((dir / name).string() + ":") != std::string::npos) return std::string(name);
  return std::nullopt;
}

// The shortest text that reads back as v: "0.3", not "0.29999999999999999".
std::string format_double(double v) {
  char buf[64];
  if (v == std::trunc(v) && std::abs(v) < 9007199254740992.0) {  // whole, below 2^53: in full
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace

RunManager::RunManager(RunRegistry& registry, ManagerOptions options)
    : registry_(registry), options_(std::move(options)), runs_dir_(options_.data_dir / "runs") {
  options_.max_concurrent_runs = std::max(1, options_.max_concurrent_runs);
  options_.threads_per_run = std::max(1, options_.threads_per_run);
  fs::create_directories(runs_dir_);
}

RunManager::~RunManager() {
  shutdown();
}

RunManager::Entry& RunManager::find(const std::string& id) {
  auto it = runs_.find(id);
  if (it == runs_.end()) throw ServiceError(ErrorCode::kNotFound, "no run '" + id + "'");
  return *it->second;
}

const RunManager::Entry& RunManager::find(const std::string& id) const {
  auto it = runs_.find(id);
  if (it == runs_.end()) throw ServiceError(ErrorCode::kNotFound, "no run '" + id + "'");
  return *it->second;
}

void RunManager::set_state(Entry& e, RunState s) {
  e.rec.state = s;
  if (is_terminal(s) && e.rec.finished_ms == 0) e.rec.finished_ms = now_ms();
  try {
    registry_.update_run(e.rec);
  } catch (const std::exception& err) {
    spdlog::error("run {}: cannot record state {}: {}", e.rec.run_id, to_string(s), err.what());
  }
  change_cv_.notify_all();
}

void RunManager::log_event(Entry& e, EventType type, std::string message) {
  EventRecord ev;
  ev.type = type;
  ev.step = e.rec.step;
  ev.revolutions = e.rec.revolutions_done;
  ev.message = std::move(message);
  ev.state = e.rec.state;
  try {
    e.last_seq = registry_.append_event(e.rec.run_id, ev).seq;
  } catch (const std::exception& err) {
    spdlog::error("run {}: cannot record event: {}", e.rec.run_id, err.what());
  }
  change_cv_.notify_all();
}

void RunManager::enqueue(Entry& e) {
  if (static_cast<int>(queue_.size()) >= options_.max_queued_runs)
    throw ServiceError(ErrorCode::kResourceExhausted, "run queue is full (" +
                                                          std::to_string(options_.max_queued_runs) +
                                                          " runs waiting; see --max-queued-runs)");
  queue_.push_back(e.rec.run_id);
  e.rec.queue_order = ++queue_counter_;
  set_state(e, RunState::kQueued);
  log_event(e, EventType::kQueued, "waiting for a worker");
  work_cv_.notify_one();
}

void RunManager::remove_from_queue(const std::string& id) {
  queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
}

// ---------------------------------------------------------------- recovery and workers

// Consecutive restarts, newest first, that found the run running at its present step: each
// took it up again from a checkpoint and it died before getting past where it had died before.
// (Other events between them, such as the RESUMED at the checkpoint's earlier step or the
// replay's checkpoints, say nothing about progress; the step of the last sample does.)
int RunManager::restarts_without_progress(const RunRecord& r) const {
  int n = 0;
  for (const EventRecord& ev :
       registry_.latest_events(r.run_id, EventType::kRecovered, kMaxFruitlessRestarts + 1)) {
    if (ev.step != r.step || ev.message.find("while the run was running") == std::string::npos)
      break;
    ++n;
  }
  return n;
}

void RunManager::recover() {
  std::unique_lock lk(mu_);
  if (recovered_) return;
  recovered_ = true;
  queue_counter_ = registry_.max_queue_order();
  std::vector<Entry*> requeue;
  for (RunRecord& rec : registry_.list_runs()) {
    auto e = std::make_unique<Entry>();
    e->rec = std::move(rec);
    e->last_seq = registry_.last_event_seq(e->rec.run_id);
    const RunState before = e->rec.state;
    try {
      e->scene = parse_scene(e->rec.scene_toml, "registry");
    } catch (const SceneError& err) {
      if (!is_terminal(before)) {
        e->rec.last_error = std::string("stored scene no longer valid: ") + err.what();
        set_state(*e, RunState::kFailed);
        log_event(*e, EventType::kError, e->rec.last_error);
      }
      runs_.emplace(e->rec.run_id, std::move(e));
      continue;
    }
    RunState after = state_after_restart(before);
    // A run that took the daemon down again and again without getting anywhere (a crash in
    // the engine, say) is not started once more: without this it would crash every restart.
    if (after == RunState::kQueued && is_active(before) &&
        restarts_without_progress(e->rec) >= kMaxFruitlessRestarts) {
      e->rec.last_error =
          "the daemon stopped " + std::to_string(kMaxFruitlessRestarts + 1) +
          " times while this run was running, without the run making progress in between; "
          "not resumed again (ResumeRun tries once more)";
      set_state(*e, RunState::kPaused);
      log_event(*e, EventType::kError, e->rec.last_error);
      spdlog::error("run {}: {}", e->rec.run_id, e->rec.last_error);
      runs_.emplace(e->rec.run_id, std::move(e));
      continue;
    }
    if (is_active(before) || before == RunState::kInterrupted) {
      log_event(*e, EventType::kRecovered,
                std::string("daemon restarted while the run was ") +
                    std::string(to_string(before)) +
                    (after == RunState::kQueued
                         ? "; continuing from the newest checkpoint"
                         : "; " + std::string(to_string(after)) +
                               " (ResumeRun continues from the newest checkpoint)"));
      spdlog::info("run {}: recovering ({} when the daemon stopped)", e->rec.run_id,
                   to_string(before));
    }
    if (after == RunState::kQueued)
      requeue.push_back(e.get());
    else if (after != before)
      set_state(*e, after);
    runs_.emplace(e->rec.run_id, std::move(e));
  }
  std::sort(requeue.begin(), requeue.end(),
            [](const Entry* a, const Entry* b) { return a->rec.queue_order < b->rec.queue_order; });
  for (Entry* e : requeue) {
    queue_.push_back(e->rec.run_id);
    e->rec.queue_order = ++queue_counter_;
    set_state(*e, RunState::kQueued);
    log_event(*e, EventType::kQueued, "waiting for a worker");
  }
  // Directories the registry does not know (a registry restored from an older backup, or
  // lost): their runs cannot be reached through the API, so say so rather than nothing.
  std::vector<std::string> strays;
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(runs_dir_, ec)) {
    const std::string name = d.path().filename().string();
    if (d.is_directory(ec) && !name.starts_with(".") && !runs_.contains(name))
      strays.push_back(name);
  }
  std::sort(strays.begin(), strays.end());
  if (!strays.empty()) {
    std::string list;
    for (const auto& n : strays) list += (list.empty() ? "" : ", ") + n;
    spdlog::warn(
        "{} run director{} in {} not in the registry (restored from an older copy, or "
        "lost?): {}; they are not served, and a new run with one of these ids moves its "
        "directory aside",
        strays.size(), strays.size() == 1 ? "y" : "ies", runs_dir_.string(), list);
  }
  ready_.store(true, std::memory_order_release);
  lk.unlock();
  for (int i = 0; i < options_.max_concurrent_runs; ++i)
    workers_.emplace_back([this] { worker_loop(); });
}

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
      lk.unlock();
      std::string error;
      // A write failed for want of space or permission, or no checkpoint can be read now:
      // paused, not failed.
      bool environment = false;
      std::vector<std::string> set_aside;
      discard_outputs_without_checkpoint(runs_dir_ / id);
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
          if (environment_error(error)) {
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
              // refuses a second open of a file with other flags in the same process).
              d.reset();
              release.reset();
              if (auto aside = set_aside_damaged_output(runs_dir_ / id, runs_dir_ / id / *name)) {
                ++e.damaged_retries;
                log_event(e, EventType::kWarning, *aside);
                spdlog::warn("run {}: {}", id, *aside);
                try {
                  enqueue(e);
                  break;
                } catch (const ServiceError&) {
                  // queue full: pause for the operator below
                }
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

void RunManager::shutdown() {
  std::vector<std::shared_ptr<RunDriver>> active;
  {
    std::lock_guard lk(mu_);
    if (!stopping_) {
      stopping_ = true;
      for (auto& [id, e] : runs_)
        if (is_active(e->rec.state) && e->driver) active.push_back(e->driver);
    }
  }
  work_cv_.notify_all();
  change_cv_.notify_all();
  // Drivers being built see stopping_ under the lock and pause before their first step.
  for (auto& d : active) d->request_pause();
  for (std::thread& t : workers_)
    if (t.joinable()) t.join();
  workers_.clear();
  {
    std::lock_guard lk(mu_);
    closed_ = true;
  }
  change_cv_.notify_all();
}

bool RunManager::closed() const {
  std::lock_guard lk(mu_);
  return closed_;
}

// ---------------------------------------------------------------- commands

void RunManager::check_limits(const Scene& scene) const {
  const std::int64_t n = resolved_particle_count(scene);
  if (options_.max_particles > 0 && n > options_.max_particles)
    throw ServiceError(ErrorCode::kResourceExhausted,
                       "scene has " + std::to_string(n) +
                           " particles; this server allows at most " +
                           std::to_string(options_.max_particles) + " (--max-particles)");
  if (options_.max_particle_steps > 0) {
    const long double steps = planned_steps(scene.revolutions, scene.drum.omega, scene.dt);
    const long double work = steps * static_cast<long double>(n);
    if (work > static_cast<long double>(options_.max_particle_steps))
      throw ServiceError(ErrorCode::kResourceExhausted,
                         "run too long: " + std::to_string(n) + " particles x " +
                             format_double(static_cast<double>(steps)) + " steps (" +
                             format_double(scene.revolutions) + " revolutions at omega " +
                             format_double(scene.drum.omega) + ", dt " + format_double(scene.dt) +
                             ") = " + format_double(static_cast<double>(work)) +
                             " particle-steps; this server allows at most " +
                             std::to_string(options_.max_particle_steps) +
                             " (--max-particle-steps)");
  }
}

void RunManager::check_new_run_id(const std::string& run_id) const {
  if (run_id.empty()) return;  // the server picks one
  if (auto why = check_run_id(run_id))
    throw ServiceError(ErrorCode::kInvalidArgument, "run_id: " + *why);
  std::lock_guard lk(mu_);
  if (runs_.count(run_id) > 0)
    throw ServiceError(ErrorCode::kAlreadyExists, "run '" + run_id + "' already exists");
}

RunView RunManager::submit(std::string run_id, const Scene& scene, bool start,
                           const std::vector<SceneWarning>& warnings) {
  check_new_run_id(run_id);
  check_limits(scene);
  const std::int64_t n = resolved_particle_count(scene);
  const std::string toml = scene_to_toml(scene);

  std::unique_lock lk(mu_);
  if (stopping_) throw ServiceError(ErrorCode::kUnavailable, "server is shutting down");
  if (options_.max_active_runs > 0) {
    const auto active = std::count_if(runs_.begin(), runs_.end(), [](const auto& kv) {
      return !is_terminal(kv.second->rec.state);
    });
    if (active >= options_.max_active_runs)
      throw ServiceError(ErrorCode::kResourceExhausted,
                         std::to_string(active) +
                             " runs are not finished yet; this server holds at most " +
                             std::to_string(options_.max_active_runs) +
                             " unfinished runs (--max-active-runs): cancel some or wait for them");
  }
  if (run_id.empty()) {
    do run_id = make_run_id(scene.name);
    while (runs_.count(run_id) > 0);
  } else if (runs_.count(run_id) > 0) {
    throw ServiceError(ErrorCode::kAlreadyExists, "run '" + run_id + "' already exists");
  }
  if (start && static_cast<int>(queue_.size()) >= options_.max_queued_runs)
    throw ServiceError(ErrorCode::kResourceExhausted, "run queue is full (" +
                                                          std::to_string(options_.max_queued_runs) +
                                                          " runs waiting; see --max-queued-runs)");

  // A directory without a registry entry is left over from elsewhere: keep it, out of the way,
  // so the new run's driver does not resume from someone else's checkpoints.
  const fs::path dir = runs_dir_ / run_id;
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    const fs::path aside = runs_dir_ / (".orphan-" + run_id + "-" + std::to_string(now_ms()));
    fs::rename(dir, aside, ec);
    if (ec)
      throw ServiceError(ErrorCode::kInternal,
                         "cannot move stale " + dir.string() + " aside: " + ec.message());
    spdlog::warn("moved stale directory {} to {}", dir.string(), aside.string());
  }
  fs::create_directories(dir, ec);
  if (ec)
    throw ServiceError(ErrorCode::kInternal, "cannot create " + dir.string() + ": " + ec.message());
  {
    std::ofstream out(dir / "scene.toml", std::ios::binary);
    out << toml;
    if (!out)
      throw ServiceError(ErrorCode::kInternal, "cannot write " + (dir / "scene.toml").string());
  }

  auto e = std::make_unique<Entry>();
  e->scene = scene;
  RunRecord& r = e->rec;
  r.run_id = run_id;
  r.name = scene.name;
  r.state = RunState::kSubmitted;
  r.scene_toml = toml;
  r.created_ms = now_ms();
  r.revolutions_planned = scene.revolutions;
  r.particle_count = n;
  r.omega = scene.drum.omega;
  r.threads = scene.threads > 0 ? std::min(scene.threads, options_.threads_per_run)
                                : options_.threads_per_run;
  if (!registry_.insert_run(r))
    throw ServiceError(ErrorCode::kAlreadyExists, "run '" + run_id + "' already exists");
  Entry& ref = *e;
  runs_.emplace(run_id, std::move(e));
  log_event(ref, EventType::kSubmitted,
            "scene '" + scene.name + "', " + std::to_string(n) + " particles, " +
                format_double(scene.revolutions) + " revolutions");
  // Settings that validate but are likely to blow up or leave the paper's regime: the same
  // warnings `grancyl validate` prints, in the run's event log.
  for (const auto& w : warnings) log_event(ref, EventType::kWarning, w.line());
  if (start) enqueue(ref);
  spdlog::info("run {}: submitted ({} particles){}", run_id, n, start ? ", queued" : "");
  return view_locked(ref);
}

RunView RunManager::start(const std::string& id) {
  {
    std::lock_guard lk(mu_);
    Entry& e = find(id);
    if (auto why = check_command(e.rec.state, Command::kStart))
      throw ServiceError(ErrorCode::kFailedPrecondition, *why);
    if (stopping_) throw ServiceError(ErrorCode::kUnavailable, "server is shutting down");
    enqueue(e);
  }
  return view(id);
}

bool RunManager::wait_until(std::unique_lock<std::mutex>& lk, Deadline deadline,
                            const std::function<bool()>& done) {
  // Answer a little before the client's deadline (a tenth of the time left, at least 20 ms
  // for the reply's way back, at most a second), so that it hears from the server rather than
  // from its own clock; and never wait longer than a minute, whatever the deadline.
  const Deadline now = std::chrono::system_clock::now();
  const auto margin = std::clamp<Deadline::duration>(
      (deadline - now) / 10, std::chrono::milliseconds(20), std::chrono::seconds(1));
  const Deadline until = std::min(deadline - margin, now + std::chrono::minutes(1));
  // Shutdown pauses or interrupts every run before it closes, so a wait for a pause still sees
  // it done; only what shutdown leaves undone is UNAVAILABLE.
  const bool in_time = change_cv_.wait_until(lk, until, [&] { return closed_ || done(); });
  if (in_time && !done())
    throw ServiceError(ErrorCode::kUnavailable, "server shut down before the call completed");
  return in_time;
}

RunView RunManager::pause(const std::string& id, bool wait, Deadline deadline) {
  std::shared_ptr<RunDriver> d;
  {
    std::unique_lock lk(mu_);
    Entry& e = find(id);
    if (auto why = check_command(e.rec.state, Command::kPause))
      throw ServiceError(ErrorCode::kFailedPrecondition, *why);
    if (e.rec.state == RunState::kQueued) {
      remove_from_queue(id);
      set_state(e, RunState::kPaused);
      log_event(e, EventType::kPaused, "paused while queued");
      return view_locked(e);
    }
    e.pause_requested = true;
    set_state(e, RunState::kPausing);
    if (!e.constructing) d = e.driver;
  }
  if (d) d->request_pause();
  if (wait) {
    std::unique_lock lk(mu_);
    Entry& e = find(id);
    if (!wait_until(lk, deadline, [&] { return e.rec.state != RunState::kPausing; }))
      throw ServiceError(ErrorCode::kDeadlineExceeded,
                         "run " + id +
                             " is still pausing when the call's deadline comes; it "
                             "pauses at the next step boundary (GetRun shows when)");
  }
  return view(id);
}

RunView RunManager::resume(const std::string& id) {
  {
    std::lock_guard lk(mu_);
    Entry& e = find(id);
    if (auto why = check_command(e.rec.state, Command::kResume))
      throw ServiceError(ErrorCode::kFailedPrecondition, *why);
    if (stopping_) throw ServiceError(ErrorCode::kUnavailable, "server is shutting down");
    e.pause_requested = false;
    enqueue(e);
  }
  return view(id);
}

RunView RunManager::checkpoint(const std::string& id, bool wait, Deadline deadline) {
  std::shared_ptr<RunDriver> d;
  std::int64_t before = 0;
  {
    std::lock_guard lk(mu_);
    Entry& e = find(id);
    if (auto why = check_command(e.rec.state, Command::kCheckpoint))
      throw ServiceError(ErrorCode::kFailedPrecondition, *why);
    before = e.requested_checkpoints;
    if (e.constructing || !e.driver)
      e.checkpoint_requested = true;
    else
      d = e.driver;
  }
  const std::uint64_t ticket = d ? d->request_checkpoint() : 0;
  if (wait) {
    std::unique_lock lk(mu_);
    Entry& e = find(id);
    // This request's checkpoint: not an interval one, nor one asked for earlier that was being
    // written when this request came (a request made while the driver was being built waits
    // for the first requested checkpoint after it).
    const auto served = [&] {
      return d ? d->checkpoints_served() >= ticket : e.requested_checkpoints > before;
    };
    if (!wait_until(lk, deadline, [&] { return served() || !is_active(e.rec.state); }))
      throw ServiceError(ErrorCode::kDeadlineExceeded,
                         "run " + id +
                             ": the checkpoint is not written when the call's "
                             "deadline comes; it is written at the next step boundary");
    if (!served() && stopping_)
      throw ServiceError(ErrorCode::kUnavailable,
                         "run " + id +
                             ": the server shut down before this checkpoint; the run was "
                             "interrupted with a checkpoint of its own and resumes at the "
                             "daemon's next start");
    // A run that could not go on (its driver could not be built, a write failed) wrote no
    // checkpoint for this request; one that finished or paused wrote one of its own.
    if (!served() && e.rec.state != RunState::kFinished && !e.rec.last_error.empty())
      throw ServiceError(ErrorCode::kAborted,
                         "run " + id + " stopped (" + std::string(to_string(e.rec.state)) +
                             ") before this checkpoint was written: " + e.rec.last_error);
  }
  return view(id);
}

RunView RunManager::cancel(const std::string& id, Deadline deadline) {
  std::shared_ptr<RunDriver> d, release;
  bool active = false;
  {
    std::unique_lock lk(mu_);
    Entry& e = find(id);
    if (auto why = check_command(e.rec.state, Command::kCancel))
      throw ServiceError(ErrorCode::kFailedPrecondition, *why);
    if (!is_active(e.rec.state)) {
      remove_from_queue(id);
      release = std::move(e.driver);
      set_state(e, RunState::kCancelled);
      log_event(e, EventType::kCancelled, "cancelled before running");
    } else {
      e.cancel_requested = true;
      active = true;
      if (!e.constructing) d = e.driver;
    }
  }
  release.reset();
  if (d) d->request_cancel();
  if (active) {
    std::unique_lock lk(mu_);
    Entry& e = find(id);
    wait_until(lk, deadline, [&] { return is_terminal(e.rec.state); });
  }
  return view(id);
}

RunView RunManager::set_omega(const std::string& id, double omega) {
  if (!std::isfinite(omega))
    throw ServiceError(ErrorCode::kInvalidArgument,
                       "omega = " + format_double(omega) + ": must be a finite number");
  // As in a scene file: a drum at rest would never finish, sample or checkpoint (all are
  // counted in revolutions).
  if (omega == 0)
    throw ServiceError(ErrorCode::kInvalidArgument,
                       "omega = 0: must be non-zero (the run's length, samples and checkpoints "
                       "are counted in revolutions; negative turns the drum the other way)");
  {
    std::lock_guard lk(mu_);
    Entry& e = find(id);
    if (auto why = check_command(e.rec.state, Command::kSteer))
      throw ServiceError(ErrorCode::kFailedPrecondition, *why);
    if (options_.max_particle_steps > 0) {
      // A slower drum needs more steps for the revolutions still to go.
      const double left = std::max(0.0, e.rec.revolutions_planned - e.rec.revolutions_done);
      const long double work =
          (static_cast<long double>(e.rec.step) + planned_steps(left, omega, e.scene.dt)) *
          static_cast<long double>(std::max<std::int64_t>(1, e.rec.particle_count));
      if (work > static_cast<long double>(options_.max_particle_steps))
        throw ServiceError(ErrorCode::kResourceExhausted,
                           "omega = " + format_double(omega) + " would make the run " +
                               format_double(static_cast<double>(work)) +
                               " particle-steps long; this server allows at most " +
                               std::to_string(options_.max_particle_steps) +
                               " (--max-particle-steps)");
    }
    e.rec.omega = omega;
    registry_.update_run(e.rec);
    log_event(e, EventType::kSteered, "omega = " + format_double(omega));
    // A run without a driver starts (or resumes) at rec.omega; one whose driver is being
    // built took its scene before this steer, and gets it once the driver exists. Handed on
    // under the lock, so that steers reach the driver in the order rec.omega took them.
    if (e.driver && !e.constructing)
      e.driver->request_omega(omega);
    else if (e.constructing)
      e.pending_omega = omega;
  }
  return view(id);
}

// ---------------------------------------------------------------- queries

RunView RunManager::view_locked(const Entry& e) const {
  RunView v;
  v.record = e.rec;
  v.particle_steps_per_second = is_active(e.rec.state) ? e.psps : 0;
  v.last_event_seq = e.last_seq;
  if (e.rec.state == RunState::kQueued) {
    auto it = std::find(queue_.begin(), queue_.end(), e.rec.run_id);
    if (it != queue_.end()) v.queue_position = static_cast<int>(it - queue_.begin()) + 1;
  }
  return v;
}

RunView RunManager::view(const std::string& id) const {
  RunView v;
  std::shared_ptr<RunDriver> d;
  {
    std::lock_guard lk(mu_);
    const Entry& e = find(id);
    v = view_locked(e);
    if (is_active(e.rec.state) && !e.constructing) d = e.driver;
  }
  if (d) {
    // Thread-safe readings of the stepping driver; never taken under mu_ (the driver's
    // callbacks take mu_).
    v.record.step = d->step();
    v.record.revolutions_done = d->revolutions_done();
    v.record.particle_count = static_cast<std::int64_t>(d->particle_count());
    v.particle_steps_per_second = d->particle_steps_per_second();
  }
  v.samples = registry_.sample_count(id);
  const RunRecord& r = v.record;
  if (is_terminal(r.state)) {
    v.eta_seconds = 0;
  } else if (v.particle_steps_per_second > 0 && r.particle_count > 0) {
    // revolutions per second = steps/s * dt * Omega / 2 pi
    const double steps_per_s = v.particle_steps_per_second / static_cast<double>(r.particle_count);
    double dt = 0;
    {
      std::lock_guard lk(mu_);
      dt = find(id).scene.dt;
    }
    const double rev_per_s = steps_per_s * dt * std::abs(r.omega) / (2 * std::numbers::pi);
    if (rev_per_s > 0)
      v.eta_seconds = std::max(0.0, r.revolutions_planned - r.revolutions_done) / rev_per_s;
  }
  return v;
}

RunView RunManager::get(const std::string& id) const {
  return view(id);
}

std::vector<RunView> RunManager::list() const {
  std::vector<std::string> ids;
  {
    std::lock_guard lk(mu_);
    std::vector<const Entry*> all;
    for (const auto& [id, e] : runs_) all.push_back(e.get());
    std::sort(all.begin(), all.end(), [](const Entry* a, const Entry* b) {
      if (a->rec.created_ms != b->rec.created_ms) return a->rec.created_ms > b->rec.created_ms;
      return a->rec.run_id > b->rec.run_id;
    });
    for (const Entry* e : all) ids.push_back(e->rec.run_id);
  }
  std::vector<RunView> out;
  out.reserve(ids.size());
  for (const std::string& id : ids) out.push_back(view(id));
  return out;
}

std::vector<Sample> RunManager::samples(const std::string& id, const SampleQuery& q) const {
  // From memory when the recent samples hold every sample the query asks for: watchers
  // following a live run never touch the registry (whose lock the run's own writes need).
  // Only pointers are taken under the lock, which the run's thread needs for every sample.
  std::vector<std::shared_ptr<const Sample>> picked;
  bool in_memory = false;
  {
    std::lock_guard lk(mu_);
    const Entry& e = find(id);
    if (!e.recent.empty() && (q.latest_only ? q.since_step < e.recent.back()->step
                                            : q.since_step >= e.recent.front()->step)) {
      in_memory = true;
      if (q.latest_only) {
        picked.push_back(e.recent.back());
      } else {
        auto it = std::upper_bound(e.recent.begin(), e.recent.end(), q.since_step,
                                   [](std::int64_t step, const auto& x) { return step < x->step; });
        for (; it != e.recent.end() &&
               (q.limit <= 0 || static_cast<std::int64_t>(picked.size()) < q.limit);
             ++it)
          picked.push_back(*it);
      }
    }
  }
  if (in_memory) {
    std::vector<Sample> out;
    out.reserve(picked.size());
    for (const auto& x : picked) {
      if (q.with_profiles) {
        out.push_back(*x);
      } else {
        Sample light = *x;  // (the profiles are dropped before they are sent)
        light.axial_profile.clear();
        light.radial_profile.clear();
        out.push_back(std::move(light));
      }
    }
    return out;
  }
  return registry_.samples(id, q);
}

std::vector<EventRecord> RunManager::events(const std::string& id, std::int64_t after_seq,
                                            std::int64_t limit) const {
  {
    std::lock_guard lk(mu_);
    find(id);
  }
  return registry_.events(id, after_seq, limit);
}

fs::path RunManager::run_dir(const std::string& id) const {
  std::lock_guard lk(mu_);
  find(id);
  return runs_dir_ / id;
}

RunCursor RunManager::cursor(const std::string& id) const {
  std::lock_guard lk(mu_);
  const Entry& e = find(id);
  return {e.rec.state, e.sample_version, e.last_seq};
}

RunCursor RunManager::wait_for_change(const std::string& id, const RunCursor& seen,
                                      std::chrono::milliseconds timeout) const {
  std::unique_lock lk(mu_);
  const Entry& e = find(id);
  auto now = [&] { return RunCursor{e.rec.state, e.sample_version, e.last_seq}; };
  change_cv_.wait_for(lk, timeout, [&] { return closed_ || !(now() == seen); });
  return now();
}

FrameView RunManager::latest_frame(const std::string& id) const {
  FrameView v;
  std::shared_ptr<RunDriver> d;
  fs::path checkpoint;
  {
    std::lock_guard lk(mu_);
    const Entry& e = find(id);
    v.version = e.sample_version;
    v.state = e.rec.state;
    v.periodic = e.scene.drum.periodic;
    v.drum_diameter = e.scene.drum.diameter;
    v.drum_length = e.scene.drum.length;
    if (e.final_frame && !e.final_frame->id.empty()) v.frame = e.final_frame;
    if (!e.constructing) d = e.driver;
    if (!d && !e.final_frame && !e.constructing && !e.rec.latest_checkpoint.empty())
      checkpoint = runs_dir_ / id / e.rec.latest_checkpoint;
  }
  if (d) {
    v.frame = d->latest_frame();
  } else if (!checkpoint.empty()) {
    // A run with no driver in this process (the daemon restarted since it stopped): its last
    // state is its newest checkpoint.
    std::shared_ptr<const Frame> read;
    try {
      read = frame_from_checkpoint(checkpoint);
    } catch (const std::exception& err) {
      spdlog::warn("run {}: cannot read the frame of {}: {}", id, checkpoint.string(), err.what());
    }
    std::lock_guard lk(mu_);
    const Entry& e = find(id);
    if (!e.driver && !e.constructing && !e.final_frame) {
      // Cached either way: a checkpoint that does not read is not tried again by every poll
      // of every stream (an empty frame stands for "none"; the next checkpoint replaces it).
      e.final_frame = read ? read : std::make_shared<const Frame>();
      v.frame = read;
    }
  }
  return v;
}

}  // namespace grancyl::server
