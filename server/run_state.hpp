// The run state machine of grancyld (docs/api.md): states, commands and which command is
// legal in which state. Plain functions, no I/O; the numeric values of RunState equal the
// grancyl.v1.RunState enum values so conversion is a cast.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace grancyl::server {

enum class RunState : int {
  kSubmitted = 1,
  kQueued = 2,
  kRunning = 3,
  kPausing = 4,
  kPaused = 5,
  kInterrupted = 6,
  kFinished = 7,
  kCancelled = 8,
  kFailed = 9,
};

enum class Command { kStart, kPause, kResume, kCheckpoint, kCancel, kSteer };

std::string_view to_string(RunState s);
std::string_view to_string(Command c);
std::optional<RunState> run_state_from_int(int v);

// Finished, cancelled or failed: nothing will change any more.
bool is_terminal(RunState s);
// Paused or interrupted: stopped, but a resume continues it.
bool is_idle(RunState s);
// Holds (or is about to hold) a worker: running or pausing.
bool is_active(RunState s);

// Empty if `c` is allowed in state `s`, else the reason (for FAILED_PRECONDITION).
std::optional<std::string> check_command(RunState s, Command c);

// The state a run must be in after a daemon restart, given its state when the daemon died.
// Running, interrupted and queued runs go back in the queue; pausing ones become paused.
RunState state_after_restart(RunState s);

}  // namespace grancyl::server
