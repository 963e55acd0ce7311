// RunManager: the run table and the queue, its commands (submit, start, pause, resume,
// checkpoint, cancel, steer) and shutdown. Recovery, the workers and the read side are in
// run_recovery.cpp, run_worker.cpp and run_queries.cpp.
#include "run_manager.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <numbers>
#include <utility>

#include "errors.hpp"
#include "grancyl/fill.hpp"
#include "grancyl/scene_file.hpp"
#include "grancyl/scene_warnings.hpp"
#include "ids.hpp"
#include "run_entry.hpp"
#include "run_outputs.hpp"

namespace grancyl::server {
namespace fs = std::filesystem;

namespace {

// The most steps a run may take (as SubmitRun's check of revolutions, scene_convert.cpp): the
// step counter must hold them.
constexpr double kMaxRunSteps = 4.0e18;

// Planned steps of a scene: revolutions / (|omega| dt / 2 pi), rounded up.
long double planned_steps(double revolutions, double omega, double dt) {
  if (omega == 0 || dt <= 0) return std::numeric_limits<long double>::infinity();  // never ends
  return std::ceil(static_cast<long double>(revolutions) * 2 * std::numbers::pi_v<long double> /
                   (std::abs(static_cast<long double>(omega)) * dt));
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

void RunManager::require(const Entry& e, Command c) {
  if (auto why = check_command(e.rec.state, c))
    throw ServiceError(ErrorCode::kFailedPrecondition, *why);
  if (e.cancelling)
    throw ServiceError(
        ErrorCode::kFailedPrecondition,
        "run " + e.rec.run_id + " is being cancelled: its damaged output is being set aside");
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

bool RunManager::queue_full() const {
  // 0: no limit, as for the other limits.
  return options_.max_queued_runs > 0 &&
         static_cast<int>(queue_.size()) >= options_.max_queued_runs;
}

void RunManager::enqueue(Entry& e) {
  if (queue_full())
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
  if (start && queue_full())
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
  r.threads =
      scene.threads > 0
          ? static_cast<int>(std::min<std::int64_t>(scene.threads, options_.threads_per_run))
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
    require(e, Command::kStart);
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
    require(e, Command::kPause);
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
    require(e, Command::kResume);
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
    require(e, Command::kCheckpoint);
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
  std::optional<std::string> damaged;
  {
    std::unique_lock lk(mu_);
    Entry& e = find(id);
    require(e, Command::kCancel);
    if (!is_active(e.rec.state)) {
      remove_from_queue(id);
      release = std::move(e.driver);
      // No worker builds this run's driver again, so a damaged output that waited for one
      // is set aside here, before the run is cancelled (so that its WARNING comes before the
      // CANCELLED event that ends every watch). Paused meanwhile: a daemon that dies during
      // the copy leaves the run waiting for the operator, not queued to run again.
      damaged = std::exchange(e.damaged_output, std::nullopt);
      if (damaged) {
        e.cancelling = true;
        if (e.rec.state == RunState::kQueued) set_state(e, RunState::kPaused);
      } else {
        set_state(e, RunState::kCancelled);
        log_event(e, EventType::kCancelled, "cancelled before running");
      }
    } else {
      e.cancel_requested = true;
      active = true;
      if (!e.constructing) d = e.driver;
    }
  }
  release.reset();
  if (damaged) {
    // Outside the lock: the copy can take seconds; the call answers once it is done.
    const fs::path dir = runs_dir_ / id;
    std::string failure;
    const auto aside =
        set_aside_damaged_output(dir, dir / *damaged, "the run was cancelled", &failure);
    std::unique_lock lk(mu_);
    Entry& e = find(id);
    const std::string note = aside
                                 ? *aside
                                 : *damaged + " is damaged and could not be set aside (" + failure +
                                       "); the run was cancelled with the file as it is";
    spdlog::warn("run {}: {}", id, note);
    log_event(e, EventType::kWarning, note);
    e.cancelling = false;
    set_state(e, RunState::kCancelled);
    log_event(e, EventType::kCancelled, "cancelled before running");
  }
  if (d) d->request_cancel();
  if (active) {
    std::unique_lock lk(mu_);
    Entry& e = find(id);
    wait_until(lk, deadline, [&] { return is_terminal(e.rec.state); });
  }
  return view(id);
}

RunView RunManager::set_omega(const std::string& id, double omega) {
  {
    std::lock_guard lk(mu_);
    Entry& e = find(id);  // an unknown run is NOT_FOUND whatever the Omega asked for
    if (!std::isfinite(omega))
      throw ServiceError(ErrorCode::kInvalidArgument,
                         "omega = " + format_double(omega) + ": must be a finite number");
    // As in a scene file: a drum at rest would never finish, sample or checkpoint (all are
    // counted in revolutions).
    if (omega == 0)
      throw ServiceError(ErrorCode::kInvalidArgument,
                         "omega = 0: must be non-zero (the run's length, samples and "
                         "checkpoints are counted in revolutions; negative turns the drum the "
                         "other way)");
    require(e, Command::kSteer);
    // As a submitted scene's drum.omega (finite and non-zero, above): the steps still to go
    // must fit the step counter. (Not validate_scene on the whole run: its step check counts
    // every revolution at the new Omega, those done included, and it would check a particle
    // list again at every steer.)
    Scene steered = e.scene;
    steered.drum.omega = omega;
    const double left = std::max(0.0, e.rec.revolutions_planned - e.rec.revolutions_done);
    if (!(static_cast<long double>(e.rec.step) + planned_steps(left, omega, e.scene.dt) <
          kMaxRunSteps)) {
      // The bound, rounded up to 3 digits (and a little above it), so that the value printed
      // passes.
      const double bound = 1.001 * left * 2 * std::numbers::pi /
                           ((kMaxRunSteps - static_cast<double>(e.rec.step)) * e.scene.dt);
      const double unit = std::pow(10.0, std::floor(std::log10(bound)) - 2);
      char range[64];
      std::snprintf(range, sizeof range, "%.3g", std::ceil(bound / unit) * unit);
      throw ServiceError(ErrorCode::kInvalidArgument,
                         "omega = " + format_double(omega) + ": allowed range |omega| >= " + range +
                             " (the " + format_double(left) +
                             " revolutions still to go must take fewer than 4e18 steps at dt " +
                             format_double(e.scene.dt) + ")");
    }
    if (options_.max_particle_steps > 0) {
      // A slower drum needs more steps for the revolutions still to go.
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
    // Warnings that this Omega brings (a Froude number past the paper's), as SubmitRun logs
    // a scene's: those the scene at the Omega it turns at now does not give already.
    Scene current = e.scene;
    current.drum.omega = e.rec.omega;
    std::vector<std::string> before;
    for (const auto& w : scene_warnings(current, derive(current))) before.push_back(w.line());
    e.rec.omega = omega;
    registry_.update_run(e.rec);
    log_event(e, EventType::kSteered, "omega = " + format_double(omega));
    for (const auto& w : scene_warnings(steered, derive(steered)))
      if (std::find(before.begin(), before.end(), w.line()) == before.end())
        log_event(e, EventType::kWarning, w.line());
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

}  // namespace grancyl::server
