// How `grancyl run` stops from outside. SIGINT (Ctrl-C), SIGTERM (kill, a batch system's time
// limit) and SIGHUP (a closed terminal; left ignored under nohup) ask the run to pause with a
// checkpoint; a second one, or one while no run is stepping, ends the process at once. A
// thread of its own takes them (sigwait), so nothing runs inside a signal handler and the run
// can never be asked after it is gone.
#pragma once

#include <signal.h>

#include <atomic>
#include <mutex>
#include <thread>

#include "grancyl/run/run_driver.hpp"

namespace grancyl::app {

class StopSignals {
 public:
  // Blocks the signals in this thread and every thread it starts later (the engine's): make
  // it before any other thread exists. Also ignores SIGPIPE, so that a pipe closed by the
  // same Ctrl-C (`grancyl run ... | tee log`) cannot kill the run before its checkpoint.
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  // From now on a signal pauses `driver`.
  void watch(RunDriver& driver);
  // The run is over (its driver may go): a first signal now is only recorded, for
  // end_as_signalled(); a second one still ends the process at once.
  void run_over();
  // The signal that asked the run to pause, 0 if none came.
  int received() const { return received_.load(); }
  // Ends the process as the signal received would have (exit status 128 + n in a shell), so
  // that a script or batch system sees it was stopped, not finished.
  [[noreturn]] void end_as_signalled() const;

 private:
  void wait_for_signals();

  sigset_t set_{};
  std::mutex mu_;
  RunDriver* driver_ = nullptr;
  bool over_ = false;
  std::atomic<int> received_{0};
  std::atomic<bool> done_{false};
  std::thread waiter_;
};

}  // namespace grancyl::app
