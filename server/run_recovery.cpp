// RunManager at start-up: the runs read back from the registry, each set to what a restart
// makes of its state, the interrupted ones queued again; then the workers start.
#include <spdlog/spdlog.h>

#include <algorithm>

#include "grancyl/scene_file.hpp"
#include "run_entry.hpp"

namespace grancyl::server {
namespace fs = std::filesystem;

// Consecutive restarts, newest first, that found the run running at its present step: each
// took it up again from a checkpoint and it died before getting past where it had died before.
// (Other events between them, such as the RESUMED at the checkpoint's earlier step or the
// replay's checkpoints, say nothing about progress; the step of the last sample does.)
int RunManager::restarts_without_progress(const RunRecord& r) const {
  int n = 0;
  for (const EventRecord& ev :
       registry_.latest_events(r.run_id, EventType::kRecovered, kMaxFruitlessRestarts + 1)) {
    if (ev.step != r.step || ev.message.find("while the run was running") == std::string::npos)
      break;
    ++n;
  }
  return n;
}

void RunManager::recover() {
  std::unique_lock lk(mu_);
  if (recovered_) return;
  recovered_ = true;
  queue_counter_ = registry_.max_queue_order();
  std::vector<Entry*> requeue;
  for (RunRecord& rec : registry_.list_runs()) {
    auto e = std::make_unique<Entry>();
    e->rec = std::move(rec);
    e->last_seq = registry_.last_event_seq(e->rec.run_id);
    const RunState before = e->rec.state;
    try {
      e->scene = parse_scene(e->rec.scene_toml, "registry");
    } catch (const SceneError& err) {
      if (!is_terminal(before)) {
        e->rec.last_error = std::string("stored scene no longer valid: ") + err.what();
        set_state(*e, RunState::kFailed);
        log_event(*e, EventType::kError, e->rec.last_error);
      }
      runs_.emplace(e->rec.run_id, std::move(e));
      continue;
    }
    RunState after = state_after_restart(before);
    // A run that took the daemon down again and again without getting anywhere (a crash in
    // the engine, say) is not started once more: without this it would crash every restart.
    if (after == RunState::kQueued && is_active(before) &&
        restarts_without_progress(e->rec) >= kMaxFruitlessRestarts) {
      e->rec.last_error =
          "the daemon stopped " + std::to_string(kMaxFruitlessRestarts + 1) +
          " times while this run was running, without the run making progress in between; "
          "not resumed again (ResumeRun tries once more)";
      set_state(*e, RunState::kPaused);
      log_event(*e, EventType::kError, e->rec.last_error);
      spdlog::error("run {}: {}", e->rec.run_id, e->rec.last_error);
      runs_.emplace(e->rec.run_id, std::move(e));
      continue;
    }
    if (is_active(before) || before == RunState::kInterrupted) {
      log_event(*e, EventType::kRecovered,
                std::string("daemon restarted while the run was ") +
                    std::string(to_string(before)) +
                    (after == RunState::kQueued
                         ? "; continuing from the newest checkpoint"
                         : "; " + std::string(to_string(after)) +
                               " (ResumeRun continues from the newest checkpoint)"));
      spdlog::info("run {}: recovering ({} when the daemon stopped)", e->rec.run_id,
                   to_string(before));
    }
    if (after == RunState::kQueued)
      requeue.push_back(e.get());
    else if (after != before)
      set_state(*e, after);
    runs_.emplace(e->rec.run_id, std::move(e));
  }
  std::sort(requeue.begin(), requeue.end(),
            [](const Entry* a, const Entry* b) { return a->rec.queue_order < b->rec.queue_order; });
  for (Entry* e : requeue) {
    queue_.push_back(e->rec.run_id);
    e->rec.queue_order = ++queue_counter_;
    set_state(*e, RunState::kQueued);
    log_event(*e, EventType::kQueued, "waiting for a worker");
  }
  // Directories the registry does not know (a registry restored from an older backup, or
  // lost): their runs cannot be reached through the API, so say so rather than nothing.
  std::vector<std::string> strays;
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(runs_dir_, ec)) {
    const std::string name = d.path().filename().string();
    if (d.is_directory(ec) && !name.starts_with(".") && !runs_.contains(name))
      strays.push_back(name);
  }
  std::sort(strays.begin(), strays.end());
  if (!strays.empty()) {
    std::string list;
    for (const auto& n : strays) list += (list.empty() ? "" : ", ") + n;
    spdlog::warn(
        "{} run director{} in {} not in the registry (restored from an older copy, or "
        "lost?): {}; they are not served, and a new run with one of these ids moves its "
        "directory aside",
        strays.size(), strays.size() == 1 ? "y" : "ies", runs_dir_.string(), list);
  }
  ready_.store(true, std::memory_order_release);
  lk.unlock();
  for (int i = 0; i < options_.max_concurrent_runs; ++i)
    workers_.emplace_back([this] { worker_loop(); });
}

}  // namespace grancyl::server
