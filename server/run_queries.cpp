// RunManager's read side: run views, samples, events, the latest frame for streams.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "run_entry.hpp"
#include "run_outputs.hpp"

namespace grancyl::server {
namespace fs = std::filesystem;

RunView RunManager::view_locked(const Entry& e) const {
  RunView v;
  v.record = e.rec;
  v.particle_steps_per_second = is_active(e.rec.state) ? e.psps : 0;
  v.last_event_seq = e.last_seq;
  if (e.rec.state == RunState::kQueued) {
    auto it = std::find(queue_.begin(), queue_.end(), e.rec.run_id);
    if (it != queue_.end()) v.queue_position = static_cast<int>(it - queue_.begin()) + 1;
  }
  return v;
}

RunView RunManager::view(const std::string& id) const {
  RunView v;
  std::shared_ptr<RunDriver> d;
  {
    std::lock_guard lk(mu_);
    const Entry& e = find(id);
    v = view_locked(e);
    if (is_active(e.rec.state) && !e.constructing) d = e.driver;
  }
  if (d) {
    // Thread-safe readings of the stepping driver; never taken under mu_ (the driver's
    // callbacks take mu_).
    v.record.step = d->step();
    v.record.revolutions_done = d->revolutions_done();
    v.record.particle_count = static_cast<std::int64_t>(d->particle_count());
    v.particle_steps_per_second = d->particle_steps_per_second();
  }
  v.samples = registry_.sample_count(id);
  const RunRecord& r = v.record;
  if (is_terminal(r.state)) {
    v.eta_seconds = 0;
  } else if (v.particle_steps_per_second > 0 && r.particle_count > 0) {
    // revolutions per second = steps/s * dt * Omega / 2 pi
    const double steps_per_s = v.particle_steps_per_second / static_cast<double>(r.particle_count);
    double dt = 0;
    {
      std::lock_guard lk(mu_);
      dt = find(id).scene.dt;
    }
    const double rev_per_s = steps_per_s * dt * std::abs(r.omega) / (2 * std::numbers::pi);
    // Beyond a century (a drum steered almost to rest) the figure says nothing and would
    // overflow a client's integer seconds: unknown instead.
    constexpr double kMaxEtaSeconds = 100 * 365.25 * 86400;
    const double eta =
        rev_per_s > 0 ? std::max(0.0, r.revolutions_planned - r.revolutions_done) / rev_per_s : -1;
    if (eta >= 0 && eta <= kMaxEtaSeconds) v.eta_seconds = eta;
  }
  return v;
}

RunView RunManager::get(const std::string& id) const {
  return view(id);
}

std::vector<RunView> RunManager::list() const {
  std::vector<std::string> ids;
  {
    std::lock_guard lk(mu_);
    std::vector<const Entry*> all;
    for (const auto& [id, e] : runs_) all.push_back(e.get());
    std::sort(all.begin(), all.end(), [](const Entry* a, const Entry* b) {
      if (a->rec.created_ms != b->rec.created_ms) return a->rec.created_ms > b->rec.created_ms;
      return a->rec.run_id > b->rec.run_id;
    });
    for (const Entry* e : all) ids.push_back(e->rec.run_id);
  }
  std::vector<RunView> out;
  out.reserve(ids.size());
  for (const std::string& id : ids) out.push_back(view(id));
  return out;
}

std::vector<Sample> RunManager::samples(const std::string& id, const SampleQuery& q) const {
  // From memory when the recent samples hold every sample the query asks for: watchers
  // following a live run never touch the registry (whose lock the run's own writes need).
  // Only pointers are taken under the lock, which the run's thread needs for every sample.
  std::vector<std::shared_ptr<const Sample>> picked;
  bool in_memory = false;
  {
    std::lock_guard lk(mu_);
    const Entry& e = find(id);
    if (!e.recent.empty() && (q.latest_only ? q.since_step < e.recent.back()->step
                                            : q.since_step >= e.recent.front()->step)) {
      in_memory = true;
      if (q.latest_only) {
        picked.push_back(e.recent.back());
      } else {
        auto it = std::upper_bound(e.recent.begin(), e.recent.end(), q.since_step,
                                   [](std::int64_t step, const auto& x) { return step < x->step; });
        for (; it != e.recent.end() &&
               (q.limit <= 0 || static_cast<std::int64_t>(picked.size()) < q.limit);
             ++it)
          picked.push_back(*it);
      }
    }
  }
  if (in_memory) {
    std::vector<Sample> out;
    out.reserve(picked.size());
    for (const auto& x : picked) {
      if (q.with_profiles) {
        out.push_back(*x);
      } else {
        Sample light = *x;  // (the profiles are dropped before they are sent)
        light.axial_profile.clear();
        light.radial_profile.clear();
        out.push_back(std::move(light));
      }
    }
    return out;
  }
  return registry_.samples(id, q);
}

std::vector<EventRecord> RunManager::events(const std::string& id, std::int64_t after_seq,
                                            std::int64_t limit) const {
  {
    std::lock_guard lk(mu_);
    find(id);
  }
  return registry_.events(id, after_seq, limit);
}

fs::path RunManager::run_dir(const std::string& id) const {
  std::lock_guard lk(mu_);
  find(id);
  return runs_dir_ / id;
}

RunCursor RunManager::cursor(const std::string& id) const {
  std::lock_guard lk(mu_);
  const Entry& e = find(id);
  return {e.rec.state, e.sample_version, e.last_seq};
}

RunCursor RunManager::wait_for_change(const std::string& id, const RunCursor& seen,
                                      std::chrono::milliseconds timeout) const {
  std::unique_lock lk(mu_);
  const Entry& e = find(id);
  auto now = [&] { return RunCursor{e.rec.state, e.sample_version, e.last_seq}; };
  change_cv_.wait_for(lk, timeout, [&] { return closed_ || !(now() == seen); });
  return now();
}

FrameView RunManager::latest_frame(const std::string& id) const {
  FrameView v;
  std::shared_ptr<RunDriver> d;
  fs::path checkpoint;
  {
    std::lock_guard lk(mu_);
    const Entry& e = find(id);
    v.version = e.sample_version;
    v.state = e.rec.state;
    v.periodic = e.scene.drum.periodic;
    v.drum_diameter = e.scene.drum.diameter;
    v.drum_length = e.scene.drum.length;
    if (e.final_frame && !e.final_frame->id.empty()) v.frame = e.final_frame;
    if (!e.constructing) d = e.driver;
    if (!d && !e.final_frame && !e.constructing && !e.rec.latest_checkpoint.empty())
      checkpoint = runs_dir_ / id / e.rec.latest_checkpoint;
  }
  if (d) {
    v.frame = d->latest_frame();
  } else if (!checkpoint.empty()) {
    // A run with no driver in this process (the daemon restarted since it stopped): its last
    // state is its newest checkpoint.
    std::shared_ptr<const Frame> read;
    try {
      read = frame_from_checkpoint(checkpoint);
    } catch (const std::exception& err) {
      spdlog::warn("run {}: cannot read the frame of {}: {}", id, checkpoint.string(), err.what());
    }
    std::lock_guard lk(mu_);
    const Entry& e = find(id);
    if (!e.driver && !e.constructing && !e.final_frame) {
      // Cached either way: a checkpoint that does not read is not tried again by every poll
      // of every stream (an empty frame stands for "none"; the next checkpoint replaces it).
      e.final_frame = read ? read : std::make_shared<const Frame>();
      v.frame = read;
    }
  }
  return v;
}

}  // namespace grancyl::server
