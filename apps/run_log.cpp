#include "run_log.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "grancyl/io/build_info.hpp"

namespace grancyl::app {

namespace {

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown host";
  return buf;
}

}  // namespace

std::string_view event_kind_name(EventKind kind) {
  switch (kind) {
    case EventKind::kStarted:
      return "started";
    case EventKind::kResumed:
      return "resumed";
    case EventKind::kPaused:
      return "paused";
    case EventKind::kCheckpoint:
      return "checkpoint";
    case EventKind::kSnapshot:
      return "snapshot";
    case EventKind::kMilestone:
      return "milestone";
    case EventKind::kWarning:
      return "warning";
    case EventKind::kError:
      return "error";
    case EventKind::kFinished:
      return "finished";
    case EventKind::kCancelled:
      return "cancelled";
  }
  return "event";
}

RunLog::RunLog(const std::filesystem::path& file) {
  std::error_code ec;
  const bool fresh = !std::filesystem::exists(file, ec);
  file_ = std::fopen(file.c_str(), "a");
  if (!file_) {
    problem_ = "cannot write the event log " + file.string() + ": " + std::strerror(errno);
    return;
  }
  if (fresh)
    std::fprintf(file_, "# time (UTC)         %12s %11s  event       message\n", "step",
                 "revolutions");
  std::fflush(file_);
}

RunLog::~RunLog() {
  if (file_) std::fclose(file_);
}

void RunLog::line(const std::string& step, const std::string& revolutions, std::string_view kind,
                  std::string_view text) {
  if (!file_) return;
  std::string one_line(text);
  for (char& c : one_line)
    if (c == '\n' || c == '\r') c = ' ';
  std::fprintf(file_, "%s %12s %11s  %-10.*s  %s\n", io::utc_now().c_str(), step.c_str(),
               revolutions.c_str(), static_cast<int>(kind.size()), kind.data(), one_line.c_str());
  std::fflush(file_);
}

void RunLog::line(std::int64_t step, double revolutions, std::string_view kind,
                  std::string_view text) {
  char revs[32];
  std::snprintf(revs, sizeof revs, "%.3f", revolutions);
  line(std::to_string(step), revs, kind, text);
}

void RunLog::begin(int threads, double planned_revolutions) {
  char plan[400];
  const std::string how_many = threads > 0 ? std::to_string(threads) : "all available";
  std::snprintf(plan, sizeof plan, "; threads %s; host %s; pid %ld; plan %g revolutions",
                how_many.c_str(), host_name().c_str(), static_cast<long>(getpid()),
                planned_revolutions);
  line("-", "-", "process", std::string(io::build_id()) + plan);
}

void RunLog::warning(std::string_view text) {
  line("-", "-", "warning", text);
}

void RunLog::event(const RunEvent& e) {
  if (e.kind == EventKind::kSnapshot) return;
  line(e.step, e.revolutions, event_kind_name(e.kind), e.message);
}

namespace {

std::string exit_text(std::string_view outcome, double wall_seconds) {
  char text[96];
  std::snprintf(text, sizeof text, "%.*s after %.1f s of wall time in this process",
                static_cast<int>(outcome.size()), outcome.data(), wall_seconds);
  return text;
}

}  // namespace

void RunLog::not_started(std::string_view error, double wall_seconds) {
  line("-", "-", "error", error);
  line("-", "-", "exit", exit_text("failed", wall_seconds));
}

void RunLog::end(std::string_view outcome, std::int64_t step, double revolutions,
                 double wall_seconds) {
  line(step, revolutions, "exit", exit_text(outcome, wall_seconds));
}

}  // namespace grancyl::app
