// The run directory's own record of `grancyl run`: <out>/events.log, one line per event of
// the run driver (UTC time, step, revolutions, kind, message), appended across every resume,
// so a run stopped and continued many times keeps when each part ran, on which build and
// with how many threads, and how long it took. The daemon keeps its own log; this is the
// single-machine runner's.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

#include "grancyl/run/run_driver.hpp"

namespace grancyl::app {

class RunLog {
 public:
  // Opens (or creates) the log for appending. A log that cannot be opened is reported by
  // problem() and every later call is a no-op: the run itself does not depend on it.
  explicit RunLog(const std::filesystem::path& file);
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  const std::string& problem() const { return problem_; }

  // The part of the run this process does (logged before the driver resumes, so without a
  // step): build, threads, host, process id, plan.
  void begin(int threads, double planned_revolutions);  // threads 0: all available
  // A warning about the scene, before the run has a step.
  void warning(std::string_view text);
  // Every event but snapshots (the snapshot file records those itself).
  void event(const RunEvent& e);
  // A run that could not start (its driver could not be built): the error and the exit.
  void not_started(std::string_view error, double wall_seconds);
  // The end of this process's part: how it ended and the wall time it took.
  void end(std::string_view outcome, std::int64_t step, double revolutions, double wall_seconds);

 private:
  void line(const std::string& step, const std::string& revolutions, std::string_view kind,
            std::string_view text);
  void line(std::int64_t step, double revolutions, std::string_view kind, std::string_view text);

  std::FILE* file_ = nullptr;
  std::string problem_;
};

// "started", "resumed", ... as the log writes them.
std::string_view event_kind_name(EventKind kind);

}  // namespace grancyl::app
