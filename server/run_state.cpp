#include "run_state.hpp"

namespace grancyl::server {

std::string_view to_string(RunState s) {
  switch (s) {
    case RunState::kSubmitted:
      return "submitted";
    case RunState::kQueued:
      return "queued";
    case RunState::kRunning:
      return "running";
    case RunState::kPausing:
      return "pausing";
    case RunState::kPaused:
      return "paused";
    case RunState::kInterrupted:
      return "interrupted";
    case RunState::kFinished:
      return "finished";
    case RunState::kCancelled:
      return "cancelled";
    case RunState::kFailed:
      return "failed";
  }
  return "unknown";
}

std::string_view to_string(Command c) {
  switch (c) {
    case Command::kStart:
      return "start";
    case Command::kPause:
      return "pause";
    case Command::kResume:
      return "resume";
    case Command::kCheckpoint:
      return "checkpoint";
    case Command::kCancel:
      return "cancel";
    case Command::kSteer:
      return "steer";
  }
  return "unknown";
}

std::optional<RunState> run_state_from_int(int v) {
  if (v < static_cast<int>(RunState::kSubmitted) || v > static_cast<int>(RunState::kFailed))
    return std::nullopt;
  return static_cast<RunState>(v);
}

bool is_terminal(RunState s) {
  return s == RunState::kFinished || s == RunState::kCancelled || s == RunState::kFailed;
}

bool is_idle(RunState s) {
  return s == RunState::kPaused || s == RunState::kInterrupted;
}

bool is_active(RunState s) {
  return s == RunState::kRunning || s == RunState::kPausing;
}

std::optional<std::string> check_command(RunState s, Command c) {
  bool ok = false;
  switch (c) {
    case Command::kStart:
      ok = s == RunState::kSubmitted;
      break;
    case Command::kPause:
      ok = s == RunState::kQueued || s == RunState::kRunning;
      break;
    case Command::kResume:
      ok = is_idle(s);
      break;
    case Command::kCheckpoint:
      ok = s == RunState::kRunning;
      break;
    case Command::kCancel:
      ok = !is_terminal(s);
      break;
    case Command::kSteer:
      ok = !is_terminal(s);
      break;
  }
  if (ok) return std::nullopt;
  std::string why =
      "cannot " + std::string(to_string(c)) + " a run that is " + std::string(to_string(s));
  if (c == Command::kStart && !is_terminal(s) && s != RunState::kSubmitted)
    why += " (already started)";
  if (c == Command::kResume && (s == RunState::kQueued || is_active(s))) why += " (not paused)";
  return why;
}

RunState state_after_restart(RunState s) {
  switch (s) {
    case RunState::kQueued:
    case RunState::kRunning:
    case RunState::kInterrupted:
      return RunState::kQueued;
    case RunState::kPausing:
      return RunState::kPaused;  // the client asked for a pause; the checkpoint stands in
    default:
      return s;
  }
}

}  // namespace grancyl::server
