// Persistent record of grancyld's runs: one SQLite database (WAL mode) in the data directory
// with a runs table, an append-only events table (seq = 1, 2, ... per run) and a samples table.
// Survives kill -9: every write is its own transaction. Thread-safe (one connection, one mutex).
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "grancyl/run/run_driver.hpp"
#include "run_state.hpp"

struct sqlite3;

namespace grancyl::server {

struct RunRecord {
  std::string run_id;
  std::string name;
  RunState state = RunState::kSubmitted;
  std::string scene_toml;       // canonical scene (scene_to_toml), re-parsed on restart
  std::int64_t created_ms = 0;  // unix epoch milliseconds; 0: not yet
  std::int64_t started_ms = 0;
  std::int64_t finished_ms = 0;
  std::int64_t step = 0;
  double revolutions_done = 0;
  double revolutions_planned = 0;
  std::int64_t particle_count = 0;
  double omega = 0;  // last requested drum angular velocity
  int threads = 0;
  std::string last_error;
  std::string final_digest;
  std::string latest_checkpoint;  // artifact name
  std::int64_t queue_order = 0;   // FIFO order of the queue, kept across restarts
};

// Kinds of the event log; values equal grancyl.v1.EventKind.
enum class EventType : int {
  kStarted = 1,
  kResumed = 2,
  kPaused = 3,
  kCheckpoint = 4,
  kSnapshot = 5,
  kMilestone = 6,
  kWarning = 7,
  kError = 8,
  kFinished = 9,
  kCancelled = 10,
  kSubmitted = 20,
  kQueued = 21,
  kInterrupted = 22,
  kRecovered = 23,
  kSteered = 24,
};
EventType event_type_of(EventKind k);

struct EventRecord {
  std::int64_t seq = 0;  // assigned by append_event
  EventType type = EventType::kMilestone;
  std::int64_t step = 0;
  double revolutions = 0;
  std::string message;
  std::int64_t time_ms = 0;  // assigned by append_event if 0
  RunState state = RunState::kSubmitted;
};

struct SampleQuery {
  std::int64_t since_step = -1;  // samples with step > since_step
  std::int64_t limit = 0;        // 0: all
  bool latest_only = false;
  bool with_profiles = true;
};

class RunRegistry {
 public:
  // Opens (creating if needed) the database file.
  explicit RunRegistry(const std::filesystem::path& db_file);
  ~RunRegistry();
  RunRegistry(const RunRegistry&) = delete;
  RunRegistry& operator=(const RunRegistry&) = delete;

  // False if the run id already exists.
  bool insert_run(const RunRecord& r);
  void update_run(const RunRecord& r);
  std::optional<RunRecord> get_run(const std::string& run_id) const;
  std::vector<RunRecord> list_runs() const;  // oldest first
  std::int64_t max_queue_order() const;

  // Appends with the next seq of the run; returns the stored record.
  EventRecord append_event(const std::string& run_id, EventRecord e);
  std::vector<EventRecord> events(const std::string& run_id, std::int64_t after_seq,
                                  std::int64_t limit = 0) const;
  std::int64_t last_event_seq(const std::string& run_id) const;
  // Events of the run with step >= min_step, in seq order.
  std::vector<EventRecord> events_from_step(const std::string& run_id, std::int64_t min_step) const;
  // The run's newest `limit` events of one type, newest first.
  std::vector<EventRecord> latest_events(const std::string& run_id, EventType type,
                                         std::int64_t limit) const;
  // Whether the run has an event of this type at this step.
  bool has_event(const std::string& run_id, EventType type, std::int64_t step) const;

  // Insert or replace by (run, step): a sample re-taken after a crash recovery replaces the
  // first copy (deterministic restarts make them equal but for the throughput figure).
  void put_sample(const std::string& run_id, const Sample& s);
  // Forgets the samples past `step` (a run resumed from a checkpoint takes them again).
  void delete_samples_after(const std::string& run_id, std::int64_t step);
  std::vector<Sample> samples(const std::string& run_id, const SampleQuery& q) const;
  std::int64_t sample_count(const std::string& run_id) const;

 private:
  void exec(const char* sql) const;
  sqlite3* db_ = nullptr;
  mutable std::mutex mu_;
};

std::int64_t now_ms();

}  // namespace grancyl::server
