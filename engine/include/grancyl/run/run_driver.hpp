// Drives one Simulation through a planned run: samples observables at the sample interval,
// writes checkpoints, time series and snapshots into the run directory, and obeys control
// requests (pause, checkpoint now, cancel) at step boundaries. Used by `grancyl run` and by
// grancyld's worker threads; it knows nothing of gRPC. Thread-safe where marked.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grancyl/records.hpp"
#include "grancyl/scene.hpp"

namespace grancyl {

class Simulation;

enum class EventKind {
  kStarted,
  kResumed,
  kPaused,
  kCheckpoint,
  kSnapshot,
  kMilestone,
  kWarning,
  kError,
  kFinished,
  kCancelled
};
struct RunEvent {
  EventKind kind;
  std::int64_t step = 0;
  double revolutions = 0;
  std::string message;  // human-readable; for kCheckpoint / kSnapshot the file path
};

// Callbacks run on the driver's thread; keep them short (queue work elsewhere).
struct RunObserver {
  std::function<void(const Sample&)> on_sample;
  std::function<void(const RunEvent&)> on_event;
};

enum class RunOutcome { kFinished, kPaused, kCancelled, kFailed };

// A change of the drum's angular velocity that a run applied at a step (a steer), as its
// kMilestone event says: "omega changed from <a> to <b>", both shortest round-trip numbers.
struct OmegaChange {
  std::int64_t step = 0;
  double omega = 0;  // Omega from this step on
};
std::string omega_change_message(double from, double to);
// The new Omega of such a message (with or without a suffix); nullopt for any other text.
std::optional<double> omega_change_target(std::string_view message);

class RunDriver {
 public:
  // Starts fresh, or resumes from the newest valid checkpoint in run_dir if there is one.
  // `applied` are the steers the run had applied before it stopped (from its event log, in
  // order): those after the checkpoint resumed from are applied again at their own steps, so
  // a run that died before a steer's checkpoint was written turns as it did, not from the
  // resume step on. scene.drum.omega beyond the last of them (a steer not yet applied) takes
  // effect at the resume step, or after the last one replayed.
  RunDriver(const Scene& scene, std::filesystem::path run_dir, RunObserver observer = {},
            std::vector<OmegaChange> applied = {});
  ~RunDriver();
  RunDriver(const RunDriver&) = delete;
  RunDriver& operator=(const RunDriver&) = delete;

  // Steps until the planned revolutions are done or a pause/cancel request arrives. On pause,
  // the state stays in memory (and a checkpoint is written if checkpoint_on_pause); call
  // run() again to resume. Throws nothing: errors become kFailed plus an error event.
  RunOutcome run();

  // Thread-safe requests, honoured at the next step boundary.
  void request_pause();
  void request_cancel();
  // Returns the request's number: it has been served once checkpoints_served() reaches it.
  std::uint64_t request_checkpoint();
  void request_omega(double omega);  // steer the drum speed (logged as an event)

  // Thread-safe progress readings.
  std::int64_t step() const;
  double revolutions_done() const;
  double revolutions_planned() const;
  std::uint64_t checkpoints_served() const;  // number of the last request a checkpoint served
  double particle_steps_per_second() const;  // over the last sample interval
  std::shared_ptr<const Frame> latest_frame() const;  // state at the last sample time
  // Samples from `step` on among the newest 256 in memory (timeseries.h5 holds every one).
  std::vector<Sample> samples_since(std::int64_t step) const;
  std::string last_error() const;
  std::filesystem::path run_dir() const;
  std::filesystem::path latest_checkpoint() const;  // empty if none
  std::size_t particle_count() const;

  void set_checkpoint_on_pause(bool v);
  void set_threads(int threads);  // before the first run()

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace grancyl
