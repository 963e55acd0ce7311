// Owns every run of the daemon: a FIFO queue, a fixed pool of worker threads (one run each,
// each run limited to threads_per_run engine threads), the RunDriver of each live run and the
// state machine of run_state.hpp. All physics happens inside RunDriver; this class only
// schedules, forwards control requests (honoured by the driver at the next step boundary) and
// records progress, samples and events in the RunRegistry. Thread-safe.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "grancyl/run/run_driver.hpp"
#include "grancyl/scene.hpp"
#include "grancyl/scene_warnings.hpp"
#include "run_registry.hpp"
#include "run_state.hpp"

namespace grancyl::server {

struct ManagerOptions {
  std::filesystem::path data_dir;       // runs live in <data_dir>/runs/<run-id>/
  int max_concurrent_runs = 1;          // worker threads
  int threads_per_run = 1;              // engine threads per run (upper bound)
  int max_queued_runs = 64;             // RESOURCE_EXHAUSTED beyond this; 0: no limit
  std::int64_t max_particles = 0;       // per run; 0: no limit
  std::int64_t max_particle_steps = 0;  // N x planned steps per run; 0: no limit
  int max_active_runs = 0;              // runs not in a terminal state; 0: no limit
};

// What GetRun / ListRuns report about one run.
struct RunView {
  RunRecord record;  // progress fields are live for running runs
  double particle_steps_per_second = 0;
  double eta_seconds = -1;  // -1: unknown
  int queue_position = 0;   // 1-based while queued
  std::int64_t samples = 0;
  std::int64_t last_event_seq = 0;
};

// Counters a stream compares to notice that something happened to a run.
struct RunCursor {
  RunState state = RunState::kSubmitted;
  std::uint64_t sample_version = 0;  // bumped on every sample (= every new frame)
  std::int64_t last_event_seq = 0;
  bool operator==(const RunCursor&) const = default;
};

struct FrameView {
  std::shared_ptr<const Frame> frame;  // null before the first sample
  std::uint64_t version = 0;           // sample_version when the frame was read
  RunState state = RunState::kSubmitted;
  bool periodic = false;
  double drum_diameter = 0;  // D [MD length]
  double drum_length = 0;    // L [MD length]
};

using Deadline = std::chrono::system_clock::time_point;

class RunManager {
 public:
  RunManager(RunRegistry& registry, ManagerOptions options);
  ~RunManager();  // shutdown()
  RunManager(const RunManager&) = delete;
  RunManager& operator=(const RunManager&) = delete;

  // Loads the registry, puts every run that was queued, running or interrupted when the
  // daemon last stopped back in the queue (its driver resumes from the newest checkpoint),
  // and starts the workers. Call once, after the server listens: a daemon that cannot serve
  // must leave its runs as they are.
  void recover();
  // True once recover() has loaded every run: before that the service answers UNAVAILABLE
  // rather than "no run" (or a submit that would take an id the registry holds).
  bool ready() const { return ready_.load(std::memory_order_acquire); }

  // The per-run limits of the options (particles, particle-steps): RESOURCE_EXHAUSTED naming
  // the limit and its flag. submit() applies it too.
  void check_limits(const Scene& scene) const;

  // INVALID_ARGUMENT for a malformed run id, ALREADY_EXISTS for a taken one; empty is fine.
  // submit() applies it too.
  void check_new_run_id(const std::string& run_id) const;

  // Errors are ServiceError (errors.hpp).
  // `warnings` (scene_warnings of `scene`) go to the new run's event log.
  RunView submit(std::string run_id, const Scene& scene, bool start,
                 const std::vector<SceneWarning>& warnings = {});
  RunView start(const std::string& id);
  RunView pause(const std::string& id, bool wait, Deadline deadline);
  RunView resume(const std::string& id);
  RunView checkpoint(const std::string& id, bool wait, Deadline deadline);
  RunView cancel(const std::string& id, Deadline deadline);
  RunView set_omega(const std::string& id, double omega);

  RunView get(const std::string& id) const;
  std::vector<RunView> list() const;  // newest first
  std::vector<Sample> samples(const std::string& id, const SampleQuery& q) const;
  std::vector<EventRecord> events(const std::string& id, std::int64_t after_seq,
                                  std::int64_t limit) const;
  std::filesystem::path run_dir(const std::string& id) const;  // NOT_FOUND if unknown

  RunCursor cursor(const std::string& id) const;
  // Returns as soon as cursor(id) differs from `seen`, after `timeout`, or once closed().
  RunCursor wait_for_change(const std::string& id, const RunCursor& seen,
                            std::chrono::milliseconds timeout) const;
  FrameView latest_frame(const std::string& id) const;

  // Pauses every active run with a checkpoint (state INTERRUPTED, resumed on restart), waits
  // for the workers and stops them. Idempotent.
  void shutdown();
  // shutdown() has finished: every run is paused or interrupted and its events are logged, so
  // streams may end (before, they still report the runs' last states and events).
  bool closed() const;

 private:
  struct Entry;
  Entry& find(const std::string& id);              // mu_ held; NOT_FOUND
  const Entry& find(const std::string& id) const;  // mu_ held; NOT_FOUND
  void worker_loop();
  RunObserver make_observer(const std::string& id);
  void on_sample(const std::string& id, const Sample& s);
  void on_event(const std::string& id, const RunEvent& ev);
  void prepare_replay(Entry& e, const RunDriver& d);  // mu_ held; after a driver is built
  int restarts_without_progress(const RunRecord& r) const;
  static constexpr int kMaxFruitlessRestarts = 5;
  static constexpr std::size_t kRecentSamples = 512;  // kept in memory per run
  void enqueue(Entry& e);                             // mu_ held
  bool queue_full() const;                            // mu_ held; max_queued_runs reached
  void remove_from_queue(const std::string& id);      // mu_ held
  // Throws FAILED_PRECONDITION if `c` cannot be applied to the run now; mu_ held.
  static void require(const Entry& e, Command c);
  void set_state(Entry& e, RunState s);                           // mu_ held; persists
  void log_event(Entry& e, EventType type, std::string message);  // mu_ held
  RunView view_locked(const Entry& e) const;                      // mu_ held
  RunView view(const std::string& id) const;  // takes mu_, reads the driver unlocked
  // False if the deadline (less a margin for the reply) came before done(); UNAVAILABLE if the
  // manager closed first.
  bool wait_until(std::unique_lock<std::mutex>& lk, Deadline deadline,
                  const std::function<bool()>& done);

  RunRegistry& registry_;
  ManagerOptions options_;
  std::filesystem::path runs_dir_;

  mutable std::mutex mu_;
  mutable std::condition_variable change_cv_;  // any run changed
  std::condition_variable work_cv_;            // queue or stopping changed
  std::map<std::string, std::unique_ptr<Entry>> runs_;
  std::deque<std::string> queue_;
  std::int64_t queue_counter_ = 0;
  bool stopping_ = false;
  bool closed_ = false;
  bool recovered_ = false;
  std::atomic<bool> ready_{false};
  std::vector<std::thread> workers_;
};

}  // namespace grancyl::server
