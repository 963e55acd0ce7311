#include "sample_follow.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <chrono>

#include "exit_codes.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "run_format.hpp"

namespace grancyl::client {

namespace v1 = grancyl::v1;

namespace {

int terminal_columns(std::FILE* out) {
  winsize ws{};
  if (ioctl(fileno(out), TIOCGWINSZ, &ws) == 0 && ws.ws_col > 20) return ws.ws_col;
  return 100;
}

v1::RunInfo get_run(Connection& c, const std::string& id) {
  v1::GetRunRequest req;
  req.set_run_id(id);
  v1::RunInfo info;
  auto ctx = c.call_context();
  c.check(c.stub().GetRun(ctx.get(), req, &info), "get run " + id);
  return info;
}

long long latest_step_before(Connection& c, const std::string& id) {
  v1::GetSamplesRequest req;
  req.set_run_id(id);
  req.set_latest_only(true);
  req.set_omit_profiles(true);
  v1::GetSamplesResponse resp;
  auto ctx = c.call_context();
  c.check(c.stub().GetSamples(ctx.get(), req, &resp), "get samples of run " + id);
  if (resp.samples().empty()) return -1;
  return resp.samples().rbegin()->step() - 1;  // so that the latest one is sent first
}

}  // namespace

FollowResult follow_samples(Connection& c, const std::string& run_id, std::FILE* out) {
  FollowResult result;
  result.run = get_run(c, run_id);
  const double planned = result.run.revolutions_planned();

  v1::WatchSamplesRequest req;
  req.set_run_id(run_id);
  req.set_since_step(latest_step_before(c, run_id));
  req.set_omit_profiles(true);
  req.set_stop_when_idle(true);  // a paused run would otherwise keep the watch open for ever
  auto ctx = c.stream_context();
  grpc::ClientContext* raw = ctx.get();
  InterruptScope scope([raw] { raw->TryCancel(); });
  auto reader = c.stub().WatchSamples(ctx.get(), req);

  const bool json = c.options().json;
  const bool tty = !json && isatty(fileno(out));
  EtaEstimator eta(planned);
  // The server's estimate means something only while the run steps.
  eta.set_server_estimate(result.run.state() == v1::RUN_STATE_RUNNING ? result.run.eta_seconds()
                                                                      : -1.0);
  const auto t0 = std::chrono::steady_clock::now();
  bool first = true, drew_bar = false;
  v1::Sample s;
  while (reader->Read(&s)) {
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!first) eta.add(wall, s.revolutions());  // the first one is from the past
    first = false;
    if (json) {
      std::fprintf(out, "%s\n", to_json(s).c_str());
    } else if (tty) {
      const std::string line =
          progress_bar_line(view_of(s, planned, eta.eta_seconds()), terminal_columns(out));
      std::fprintf(out, "\r\033[K%s", line.c_str());
      drew_bar = true;
    } else {
      std::fprintf(out, "%s\n", sample_line(view_of(s, planned, eta.eta_seconds())).c_str());
    }
    std::fflush(out);
  }
  const grpc::Status status = reader->Finish();
  if (drew_bar) std::fputc('\n', out), std::fflush(out);
  if (scope.interrupted()) {
    result.interrupted = true;
    try {
      result.run = get_run(c, run_id);
    } catch (const ClientError&) {
      // Keep the state seen at the start; the user only asked to stop watching.
    }
    return result;
  }
  c.check(status, "watch run " + run_id);
  result.run = get_run(c, run_id);
  return result;
}

void for_each_stored_sample(Connection& c, const std::string& run_id, bool profiles, int page,
                            const std::function<void(const v1::Sample&)>& each) {
  long long since = -1;
  for (;;) {
    v1::GetSamplesRequest req;
    req.set_run_id(run_id);
    req.set_since_step(since);
    req.set_max_samples(page);
    req.set_omit_profiles(!profiles);
    v1::GetSamplesResponse resp;
    auto ctx = c.call_context();
    c.check(c.stub().GetSamples(ctx.get(), req, &resp), "get samples of run " + run_id);
    for (const auto& s : resp.samples()) {
      each(s);
      since = s.step();
    }
    if (!resp.truncated() && resp.samples_size() < page) return;
  }
}

}  // namespace grancyl::client
