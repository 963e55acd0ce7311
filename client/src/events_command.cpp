// events ID [--follow]: the run's event log, then (with --follow) new events as they happen.
#include <cstdio>

#include "commands.hpp"
#include "interrupt.hpp"
#include "run_format.hpp"

namespace grancyl::client {

namespace v1 = grancyl::v1;

namespace {

void print_event(const v1::Event& e, bool json) {
  std::printf("%s\n", json ? to_json(e).c_str() : event_line(e).c_str());
  std::fflush(stdout);
}

}  // namespace

int events_command(Connection& c, const EventsArgs& a) {
  const bool json = c.options().json;
  if (!a.follow) {
    v1::GetEventsRequest req;
    req.set_run_id(a.run_id);
    req.set_after_seq(a.after);
    for (bool more = true; more;) {  // pages of at most 4 MiB
      v1::GetEventsResponse resp;
      auto ctx = c.call_context();
      c.check(c.stub().GetEvents(ctx.get(), req, &resp), "events of run " + a.run_id);
      for (const auto& e : resp.events()) print_event(e, json);
      more = resp.truncated() && resp.events_size() > 0;
      if (more) req.set_after_seq(resp.events(resp.events_size() - 1).seq());
    }
    return 0;
  }
  v1::WatchEventsRequest req;
  req.set_run_id(a.run_id);
  req.set_after_seq(a.after);
  auto ctx = c.stream_context();
  grpc::ClientContext* raw = ctx.get();
  InterruptScope scope([raw] { raw->TryCancel(); });
  auto reader = c.stub().WatchEvents(ctx.get(), req);
  v1::Event e;
  while (reader->Read(&e)) print_event(e, json);
  const grpc::Status status = reader->Finish();
  if (scope.interrupted()) return 0;
  c.check(status, "follow events of run " + a.run_id);
  return 0;
}

}  // namespace grancyl::client
