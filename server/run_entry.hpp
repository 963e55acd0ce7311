// RunManager's per-run state (RunManager::Entry), shared by its parts: run_manager.cpp
// (commands), run_recovery.cpp (the registry read back at start-up), run_worker.cpp (workers
// that drive the engine) and run_queries.cpp (views, samples, events, frames).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <tuple>

#include "run_manager.hpp"

namespace grancyl::server {

// Mutable state of one run; guarded by RunManager::mu_.
struct RunManager::Entry {
  RunRecord rec;
  Scene scene;
  std::shared_ptr<RunDriver> driver;  // live (running or paused in memory); null otherwise
  bool constructing = false;          // a worker is building the driver
  bool pause_requested = false;       // a client asked for the pause in progress
  bool cancel_requested = false;
  // CancelRun is setting the damaged output aside (outside the lock): other commands wait.
  bool cancelling = false;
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
  // An output file a failed write damaged ("snapshots.h5"), to be set aside and salvaged by
  // the worker that builds the next driver, outside the lock (the copy can take seconds).
  std::optional<std::string> damaged_output;
};

}  // namespace grancyl::server
