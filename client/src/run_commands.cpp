// submit, list, status and the run-control commands.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "run_format.hpp"
#include "sample_follow.hpp"

namespace grancyl::client {

namespace v1 = grancyl::v1;

namespace {

std::string read_scene_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ClientError(ExitCode::kUsage, "scene file " + path +
                                            " is a directory: give the path of a run's TOML scene");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw ClientError(ExitCode::kUsage,
                      "cannot read scene file " + path + ": give the path of a run's TOML scene");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void print_lines(const std::vector<std::string>& lines) {
  for (const auto& l : lines) std::printf("%s\n", l.c_str());
}

// A control command's answer: the run's new state, one line (or its RunInfo as JSON).
int print_run(const Connection& c, const v1::RunInfo& info) {
  if (c.options().json)
    std::printf("%s\n", to_json(info).c_str());
  else
    std::printf("%s\n", run_summary(info).c_str());
  return 0;
}

// After following a run to its end: 0 if it finished, else 3.
int final_status(const FollowResult& f, bool json) {
  if (f.interrupted) {
    std::fprintf(stderr, "stopped watching; run %s is left %s\n", f.run.run_id().c_str(),
                 state_name(f.run.state()).c_str());
    return 0;
  }
  if (json)
    std::printf("%s\n", to_json(f.run).c_str());
  else
    std::fprintf(stderr, "%s\n", run_summary(f.run).c_str());
  // Only a finished run is a success: failed, cancelled, or stopped on the way (paused,
  // interrupted; or resumed again between the stream's end and the last GetRun).
  const v1::RunState s = f.run.state();
  const std::string& id = f.run.run_id();
  if (!json && s != v1::RUN_STATE_FINISHED && s != v1::RUN_STATE_FAILED &&
      s != v1::RUN_STATE_CANCELLED) {
    if (s == v1::RUN_STATE_PAUSED)
      std::fprintf(stderr, "run %s is paused, not finished: `grancyl-client resume %s` goes on\n",
                   id.c_str(), id.c_str());
    else if (s == v1::RUN_STATE_INTERRUPTED)
      std::fprintf(stderr,
                   "run %s was interrupted by a daemon shutdown: it goes on by itself when "
                   "grancyld starts again\n",
                   id.c_str());
    else if (s == v1::RUN_STATE_SUBMITTED)
      std::fprintf(stderr, "run %s was never started: `grancyl-client start %s` queues it\n",
                   id.c_str(), id.c_str());
    else
      std::fprintf(stderr, "run %s is %s, not finished: `grancyl-client watch %s` follows it\n",
                   id.c_str(), state_name(s).c_str(), id.c_str());
  }
  return s == v1::RUN_STATE_FINISHED ? 0 : static_cast<int>(ExitCode::kServer);
}

}  // namespace

int submit_command(Connection& c, const SubmitArgs& a) {
  v1::SubmitRunRequest req;
  req.set_scene_toml(read_scene_file(a.scene_file));
  req.set_run_id(a.run_id);
  req.set_start(a.start || a.wait);
  req.set_validate_only(a.validate_only);
  v1::SubmitRunResponse resp;
  auto ctx = c.call_context();
  c.check(c.stub().SubmitRun(ctx.get(), req, &resp), "submit " + a.scene_file);
  for (const auto& w : resp.warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());

  if (a.validate_only) {
    if (c.options().json)
      std::printf("%s\n", to_json(resp).c_str());
    else
      std::printf("%s", resp.scene_toml().c_str());
    return 0;
  }
  const std::string& id = resp.run().run_id();
  if (c.options().json && !a.wait)
    std::printf("%s\n", to_json(resp.run()).c_str());
  else if (!c.options().json)
    std::printf("%s\n", id.c_str());
  std::fflush(stdout);
  if (!a.wait) return 0;
  // Progress (with --json, the samples) goes to stderr so that stdout holds only the id or
  // the final RunInfo.
  return final_status(follow_samples(c, id, stderr), c.options().json);
}

int list_command(Connection& c, const ListArgs& a) {
  v1::ListRunsRequest req;
  for (const auto& s : a.states) {
    const auto state = parse_state(s);
    if (!state)
      throw ClientError(ExitCode::kUsage,
                        "unknown state '" + s +
                            "': use submitted, queued, running, pausing, paused, interrupted, "
                            "finished, cancelled or failed");
    req.add_states(*state);
  }
  v1::ListRunsResponse all;
  for (;;) {
    v1::ListRunsResponse page;
    auto ctx = c.call_context();
    c.check(c.stub().ListRuns(ctx.get(), req, &page), "list runs");
    for (auto& r : *page.mutable_runs()) *all.add_runs() = std::move(r);
    if (page.next_page_token().empty()) break;
    req.set_page_token(page.next_page_token());
  }
  if (c.options().json) {
    std::printf("%s\n", to_json(all).c_str());
    return 0;
  }
  if (all.runs().empty()) {
    std::printf("no runs%s; submit one with `grancyl-client submit SCENE.toml`\n",
                a.states.empty() ? "" : " in those states");
    return 0;
  }
  print_lines(run_table({all.runs().begin(), all.runs().end()}));
  return 0;
}

int status_command(Connection& c, const StatusArgs& a) {
  v1::GetRunRequest req;
  req.set_run_id(a.run_id);
  req.set_include_scene(a.scene);
  v1::RunInfo info;
  auto ctx = c.call_context();
  c.check(c.stub().GetRun(ctx.get(), req, &info), "status of run " + a.run_id);
  if (c.options().json) {
    std::printf("%s\n", to_json(info).c_str());
    return 0;
  }
  print_lines(run_details(info));
  if (info.samples() > 0) {
    std::vector<v1::Sample> samples;
    for_each_stored_sample(c, a.run_id, false, 100'000,
                           [&](const v1::Sample& s) { samples.push_back(s); });
    print_lines(segregation_details(samples));
  }
  if (a.scene) std::printf("\n%s", info.scene_toml().c_str());
  return 0;
}

int control_command(Connection& c, Control what, const ControlArgs& a) {
  v1::RunInfo info;
  auto ctx = c.call_context();
  grpc::Status status;
  std::string action;
  switch (what) {
    case Control::kStart: {
      v1::StartRunRequest req;
      req.set_run_id(a.run_id);
      status = c.stub().StartRun(ctx.get(), req, &info);
      action = "start run ";
      break;
    }
    case Control::kPause: {
      v1::PauseRunRequest req;
      req.set_run_id(a.run_id);
      req.set_wait(a.wait);
      status = c.stub().PauseRun(ctx.get(), req, &info);
      action = "pause run ";
      break;
    }
    case Control::kResume: {
      v1::ResumeRunRequest req;
      req.set_run_id(a.run_id);
      status = c.stub().ResumeRun(ctx.get(), req, &info);
      action = "resume run ";
      break;
    }
    case Control::kCheckpoint: {
      v1::CheckpointRunRequest req;
      req.set_run_id(a.run_id);
      req.set_wait(a.wait);
      status = c.stub().CheckpointRun(ctx.get(), req, &info);
      action = "checkpoint run ";
      break;
    }
    case Control::kCancel: {
      v1::CancelRunRequest req;
      req.set_run_id(a.run_id);
      status = c.stub().CancelRun(ctx.get(), req, &info);
      action = "cancel run ";
      break;
    }
  }
  c.check(status, action + a.run_id);
  return print_run(c, info);
}

int steer_command(Connection& c, const SteerArgs& a) {
  if (!std::isfinite(a.omega) || a.omega == 0)
    throw ClientError(ExitCode::kUsage,
                      "steer: omega must be a finite non-zero number (rad per "
                      "MD time unit; negative turns the drum the other way)");
  // The event log's end before the steer: grancyld logs the warnings a new Omega brings (a
  // Froude number past the paper's) as WARNING events right after the STEERED one.
  v1::GetRunRequest get;
  get.set_run_id(a.run_id);
  v1::RunInfo before;
  auto ctx0 = c.call_context();
  c.check(c.stub().GetRun(ctx0.get(), get, &before), "steer run " + a.run_id);
  v1::SetOmegaRequest req;
  req.set_run_id(a.run_id);
  req.set_omega(a.omega);
  v1::RunInfo info;
  auto ctx = c.call_context();
  c.check(c.stub().SetOmega(ctx.get(), req, &info), "steer run " + a.run_id);
  v1::GetEventsRequest events;
  events.set_run_id(a.run_id);
  events.set_after_seq(before.last_event_seq());
  v1::GetEventsResponse log;
  auto ctx2 = c.call_context();
  if (c.stub().GetEvents(ctx2.get(), events, &log).ok()) {
    bool steered = false;
    for (const auto& e : log.events()) {
      if (e.kind() == v1::EVENT_KIND_STEERED) {
        steered = true;
      } else if (steered && e.kind() == v1::EVENT_KIND_WARNING) {
        std::fprintf(stderr, "warning: %s\n", e.message().c_str());
      } else if (steered) {
        break;  // the steer's own warnings are over
      }
    }
  }
  return print_run(c, info);
}

int watch_command(Connection& c, const std::string& run_id) {
  return final_status(follow_samples(c, run_id, stdout), c.options().json);
}

}  // namespace grancyl::client
