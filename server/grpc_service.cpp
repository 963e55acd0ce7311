#include "grpc_service.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <thread>

#include "artifacts.hpp"
#include "errors.hpp"
#include "frame_filter.hpp"
#include "frame_parts.hpp"
#include "grancyl/run/output_sizes.hpp"
#include "grancyl/scene_file.hpp"
#include "grancyl/scene_warnings.hpp"
#include "paging.hpp"
#include "proto_convert.hpp"
#include "scene_convert.hpp"

namespace grancyl::server {
namespace v1 = grancyl::v1;
using grpc::ServerContext;
using grpc::Status;

namespace {

Deadline deadline_of(const ServerContext* ctx) {
  return ctx->deadline();
}

// A stream ends UNAVAILABLE only once shutdown has paused or interrupted the runs, and only
// after one more pass that sends what they logged last: a stream notes closed() before it
// reads, and ends, if the run's state does not end it first, after that read.
Status shutting_down() {
  return {grpc::StatusCode::UNAVAILABLE, "server is shutting down"};
}

// stop_when_idle: also when nothing will happen until a client acts (paused, interrupted, or
// submitted and never started).
bool stream_done(RunState s, bool stop_when_idle) {
  return is_terminal(s) || (stop_when_idle && (is_idle(s) || s == RunState::kSubmitted));
}

}  // namespace

// Authenticates the call (when tokens are configured), then runs a handler body, mapping
// domain errors to gRPC status codes.
template <class F>
Status GrancylService::guarded(ServerContext* ctx, const char* method, F&& body) {
  if (options_.auth) {
    const Status st =
        options_.auth->authenticate(*ctx, std::string("/grancyl.v1.Grancyl/") + method);
    if (!st.ok()) return st;
  }
  // The port is served before the runs are recovered (see main.cpp): a moment's UNAVAILABLE,
  // which gRPC clients may retry.
  if (!manager_.ready())
    return {grpc::StatusCode::UNAVAILABLE, "grancyld is starting: recovering its runs"};
  try {
    return body();
  } catch (const ServiceError& e) {
    if (e.code() == ErrorCode::kInternal) spdlog::error("{}: {}", method, e.what());
    return to_status(e);
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", method, e.what());
    return {grpc::StatusCode::INTERNAL, e.what()};
  }
}

std::int64_t GrancylService::client_budget() const {
  return std::min(options_.client_receive_bytes, options_.max_send_message_bytes) - 1024;
}

void GrancylService::check_send_size(const google::protobuf::Message& m,
                                     const std::string& hint) const {
  const auto bytes = static_cast<std::int64_t>(m.ByteSizeLong());
  if (bytes > options_.max_send_message_bytes)
    throw ServiceError(ErrorCode::kResourceExhausted,
                       "response of " + std::to_string(bytes) +
                           " bytes exceeds the server's limit of " +
                           std::to_string(options_.max_send_message_bytes) +
                           " bytes (--max-send-message-bytes); " + hint);
}

std::shared_ptr<const v1::Frame> GrancylService::encoded_frame(
    const std::string& key, const std::shared_ptr<const Frame>& frame,
    const std::function<v1::Frame()>& encode) {
  {
    std::lock_guard lk(frames_mu_);
    for (const EncodedFrame& f : frames_)
      if (f.frame == frame && f.key == key) return f.msg;
  }
  auto msg = std::make_shared<const v1::Frame>(encode());  // outside the lock
  std::lock_guard lk(frames_mu_);
  frames_.push_front({key, frame, msg});
  if (frames_.size() > 32) frames_.pop_back();
  return msg;
}

// Counts one open server stream for the duration of a handler: at most --max-streams in all
// and --max-streams-per-client from one client address.
class GrancylService::StreamSlot {
 public:
  StreamSlot(GrancylService& s, ServerContext* ctx, const char* method)
      : s_(s), ctx_(ctx), method_(method), client_(peer_address(ctx->peer())) {
    std::lock_guard lk(s_.streams_mu_);
    if (s_.streams_ >= s_.options_.max_streams)
      throw ServiceError(ErrorCode::kResourceExhausted,
                         "too many open streams: " + std::to_string(s_.streams_) + " of at most " +
                             std::to_string(s_.options_.max_streams) + " (--max-streams)");
    int& mine = s_.streams_by_client_[client_];
    if (s_.options_.max_streams_per_client > 0 && mine >= s_.options_.max_streams_per_client) {
      if (mine == 0) s_.streams_by_client_.erase(client_);
      throw ServiceError(ErrorCode::kResourceExhausted,
                         "too many open streams from " + client_ + ": " + std::to_string(mine) +
                             " of at most " + std::to_string(s_.options_.max_streams_per_client) +
                             " per client (--max-streams-per-client)");
    }
    ++mine;
    ++s_.streams_;
    s_.slots_.insert(this);
  }
  ~StreamSlot() {
    std::lock_guard lk(s_.streams_mu_);
    s_.slots_.erase(this);
    --s_.streams_;
    auto it = s_.streams_by_client_.find(client_);
    if (it != s_.streams_by_client_.end() && --it->second <= 0) s_.streams_by_client_.erase(it);
  }
  StreamSlot(const StreamSlot&) = delete;
  StreamSlot& operator=(const StreamSlot&) = delete;

  // writer->Write(msg), watched: a write the client does not take within --stream-stall-timeout
  // gets the stream cancelled (see the monitor in the constructor of GrancylService).
  template <class Writer, class Message>
  bool write(Writer* writer, const Message& msg) {
    writing_since_.store(std::chrono::steady_clock::now().time_since_epoch().count());
    const bool ok = writer->Write(msg);
    writing_since_.store(0);
    return ok;
  }

  // Called by the monitor with streams_mu_ held: cancels the stream if its current write has
  // been waiting for longer than `limit`. True if it did.
  bool drop_if_stalled(std::chrono::steady_clock::time_point now,
                       std::chrono::steady_clock::duration limit) {
    const auto since = writing_since_.load();
    if (since == 0 || dropped_) return false;
    const auto waited =
        now - std::chrono::steady_clock::time_point(std::chrono::steady_clock::duration(since));
    if (waited < limit) return false;
    dropped_ = true;
    spdlog::warn(
        "{} from {}: the client has not read for {:.0f} s; dropping the stream "
        "(--stream-stall-timeout)",
        method_, ctx_->peer(), std::chrono::duration<double>(waited).count());
    ctx_->TryCancel();
    return true;
  }

 private:
  GrancylService& s_;
  ServerContext* ctx_;
  const char* method_;
  std::string client_;
  std::atomic<std::chrono::steady_clock::rep> writing_since_{0};
  bool dropped_ = false;  // streams_mu_
};

GrancylService::GrancylService(RunManager& manager, ServiceOptions options)
    : manager_(manager), options_(std::move(options)) {
  if (options_.stream_stall_timeout.count() > 0)
    monitor_ = std::thread([this] {
      std::unique_lock lk(streams_mu_);
      while (!stop_monitor_) {
        monitor_cv_.wait_for(lk, std::chrono::milliseconds(250));
        const auto now = std::chrono::steady_clock::now();
        for (StreamSlot* slot : slots_)
          dropped_streams_ += slot->drop_if_stalled(now, options_.stream_stall_timeout);
      }
    });
}

GrancylService::~GrancylService() {
  {
    std::lock_guard lk(streams_mu_);
    stop_monitor_ = true;
  }
  monitor_cv_.notify_all();
  if (monitor_.joinable()) monitor_.join();
}

Status GrancylService::SubmitRun(ServerContext* ctx, const v1::SubmitRunRequest* req,
                                 v1::SubmitRunResponse* resp) {
  return guarded(ctx, "SubmitRun", [&] {
    if (req->scene_toml().empty() && !req->has_scene())
      throw ServiceError(ErrorCode::kInvalidArgument,
                         "scene_toml / scene: give the scene as TOML text, a SceneConfig, or both");
    const Scene scene = scene_from_request(*req, options_.runs_dir);
    resp->set_scene_toml(scene_to_toml(scene));
    const DerivedQuantities derived = derive(scene);
    auto warnings = scene_warnings(scene, derived);
    // Not refused: other runs may finish and free the space first.
    if (auto disk = disk_space_warning(scene, derived.n, options_.runs_dir))
      warnings.push_back(*disk);
    for (const auto& w : warnings) resp->add_warnings(w.line());
    // A long particle list makes the echo large: leave it out rather than send a response the
    // client cannot take after its run was created.
    if (static_cast<std::int64_t>(resp->ByteSizeLong()) > client_budget()) {
      const std::size_t bytes = resp->scene_toml().size();
      resp->clear_scene_toml();
      resp->add_warnings("scene_toml: the canonical scene (" + std::to_string(bytes) +
                         " bytes) is left out of this response, which must stay under the 4 MiB "
                         "gRPC clients accept by default; GetRun with include_scene returns it "
                         "to a client with a larger receive limit");
    }
    manager_.check_limits(scene);
    manager_.check_new_run_id(req->run_id());  // validate_only answers as a submit would
    if (req->validate_only()) return Status::OK;
    to_proto(manager_.submit(req->run_id(), scene, req->start(), warnings), false,
             resp->mutable_run());
    return Status::OK;
  });
}

Status GrancylService::StartRun(ServerContext* ctx, const v1::StartRunRequest* req,
                                v1::RunInfo* resp) {
  return guarded(ctx, "StartRun", [&] {
    require_run_id(req->run_id());
    to_proto(manager_.start(req->run_id()), false, resp);
    return Status::OK;
  });
}

Status GrancylService::PauseRun(ServerContext* ctx, const v1::PauseRunRequest* req,
                                v1::RunInfo* resp) {
  return guarded(ctx, "PauseRun", [&] {
    require_run_id(req->run_id());
    to_proto(manager_.pause(req->run_id(), req->wait(), deadline_of(ctx)), false, resp);
    return Status::OK;
  });
}

Status GrancylService::ResumeRun(ServerContext* ctx, const v1::ResumeRunRequest* req,
                                 v1::RunInfo* resp) {
  return guarded(ctx, "ResumeRun", [&] {
    require_run_id(req->run_id());
    to_proto(manager_.resume(req->run_id()), false, resp);
    return Status::OK;
  });
}

Status GrancylService::CheckpointRun(ServerContext* ctx, const v1::CheckpointRunRequest* req,
                                     v1::RunInfo* resp) {
  return guarded(ctx, "CheckpointRun", [&] {
    require_run_id(req->run_id());
    to_proto(manager_.checkpoint(req->run_id(), req->wait(), deadline_of(ctx)), false, resp);
    return Status::OK;
  });
}

Status GrancylService::CancelRun(ServerContext* ctx, const v1::CancelRunRequest* req,
                                 v1::RunInfo* resp) {
  return guarded(ctx, "CancelRun", [&] {
    require_run_id(req->run_id());
    to_proto(manager_.cancel(req->run_id(), deadline_of(ctx)), false, resp);
    return Status::OK;
  });
}

Status GrancylService::SetOmega(ServerContext* ctx, const v1::SetOmegaRequest* req,
                                v1::RunInfo* resp) {
  return guarded(ctx, "SetOmega", [&] {
    require_run_id(req->run_id());
    to_proto(manager_.set_omega(req->run_id(), req->omega()), false, resp);
    return Status::OK;
  });
}

Status GrancylService::GetRun(ServerContext* ctx, const v1::GetRunRequest* req, v1::RunInfo* resp) {
  return guarded(ctx, "GetRun", [&] {
    require_run_id(req->run_id());
    to_proto(manager_.get(req->run_id()), req->include_scene(), resp);
    check_send_size(*resp, "call again without include_scene");
    return Status::OK;
  });
}

Status GrancylService::ListRuns(ServerContext* ctx, const v1::ListRunsRequest* req,
                                v1::ListRunsResponse* resp) {
  return guarded(ctx, "ListRuns", [&] {
    std::vector<RunState> states;
    for (int s : req->states()) states.push_back(from_proto(static_cast<v1::RunState>(s)));
    if (req->page_size() < 0)
      throw ServiceError(ErrorCode::kInvalidArgument, "page_size: must be >= 0");
    std::size_t first = 0;
    if (!req->page_token().empty()) {
      const std::string& t = req->page_token();
      const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), first);
      if (ec != std::errc() || end != t.data() + t.size())
        throw ServiceError(ErrorCode::kInvalidArgument,
                           "page_token: '" + t + "' is not a token from ListRuns");
    }
    const std::size_t page = req->page_size() > 0
                                 ? static_cast<std::size_t>(req->page_size())
                                 : static_cast<std::size_t>(options_.default_page_size);
    std::vector<RunView> runs = manager_.list();
    if (!states.empty())
      std::erase_if(runs, [&](const RunView& v) {
        return std::find(states.begin(), states.end(), v.record.state) == states.end();
      });
    for (std::size_t i = first; i < runs.size() && i < first + page; ++i)
      to_proto(runs[i], false, resp->add_runs());
    if (first + page < runs.size()) resp->set_next_page_token(std::to_string(first + page));
    check_send_size(*resp, "ask for a smaller page_size");
    return Status::OK;
  });
}

Status GrancylService::GetSamples(ServerContext* ctx, const v1::GetSamplesRequest* req,
                                  v1::GetSamplesResponse* resp) {
  return guarded(ctx, "GetSamples", [&] {
    require_run_id(req->run_id());
    if (req->max_samples() < 0)
      throw ServiceError(ErrorCode::kInvalidArgument, "max_samples: must be >= 0");
    SampleQuery q;
    q.since_step = req->has_since_step() ? req->since_step() : -1;
    // Read at most a page's worth from the registry, so that paging through a long run reads
    // each sample once, not the whole rest of the run per page.
    q.limit = bounded_read(req->max_samples());
    q.latest_only = req->latest_only();
    q.with_profiles = !req->omit_profiles();
    const RunCursor c = manager_.cursor(req->run_id());
    resp->set_state(to_proto(c.state));
    // Samples up to the client budget, then `truncated`: the client pages on with since_step.
    const std::vector<Sample> batch = manager_.samples(req->run_id(), q);
    const bool cut = fill_page(
        *resp->mutable_samples(), batch,
        [&](const Sample& s, v1::Sample* m) { to_proto(s, q.with_profiles, m); },
        static_cast<std::int64_t>(resp->ByteSizeLong()) + 2, client_budget());
    resp->set_truncated(cut || more_than_read(batch.size(), req->max_samples()));
    check_send_size(*resp, "one sample is larger than that: set omit_profiles");
    return Status::OK;
  });
}

Status GrancylService::WatchSamples(ServerContext* ctx, const v1::WatchSamplesRequest* req,
                                    grpc::ServerWriter<v1::Sample>* writer) {
  return guarded(ctx, "WatchSamples", [&]() -> Status {
    require_run_id(req->run_id());
    StreamSlot slot(*this, ctx, "WatchSamples");
    SampleQuery q;
    q.since_step = req->has_since_step() ? req->since_step() : -1;
    q.limit = 256;
    q.with_profiles = !req->omit_profiles();
    // State first, then samples: a run's last sample is stored before it turns terminal. The
    // cursor that wait_for_change returns was taken before the next batch is read, so it
    // serves as that iteration's state (one lock fewer per sample: the run's thread needs the
    // same lock for every sample it records).
    RunCursor seen = manager_.cursor(req->run_id());
    for (;;) {
      if (ctx->IsCancelled()) return Status::CANCELLED;
      const bool closing = manager_.closed();
      const std::vector<Sample> batch = manager_.samples(req->run_id(), q);
      for (const Sample& s : batch) {
        v1::Sample msg;
        to_proto(s, q.with_profiles, &msg);
        if (!slot.write(writer, msg)) return Status::CANCELLED;
        q.since_step = s.step;
      }
      if (static_cast<std::int64_t>(batch.size()) == q.limit) {
        seen = manager_.cursor(req->run_id());
        continue;
      }
      if (closing) seen = manager_.cursor(req->run_id());  // final: nothing changes now
      if (stream_done(seen.state, req->stop_when_idle())) return Status::OK;
      if (closing) return shutting_down();
      seen = manager_.wait_for_change(req->run_id(), seen, options_.poll);
    }
  });
}

Status GrancylService::StreamSnapshots(ServerContext* ctx, const v1::StreamSnapshotsRequest* req,
                                       grpc::ServerWriter<v1::Frame>* writer) {
  return guarded(ctx, "StreamSnapshots", [&]() -> Status {
    require_run_id(req->run_id());
    const FrameSelection sel = selection_from(*req);
    const double asked = req->max_frames_per_second();
    // Below one frame in 1000 s the period would overflow the clock's duration (and switch
    // the cap off): such a rate is max_frames = 1 with a later call.
    constexpr double kMinFramesPerSecond = 1e-3;
    if (!std::isfinite(asked) || asked < 0 || (asked > 0 && asked < kMinFramesPerSecond))
      throw ServiceError(ErrorCode::kInvalidArgument,
                         "max_frames_per_second = " + std::to_string(asked) +
                             ": allowed range [0.001, " +
                             std::to_string(options_.max_frames_per_second) +
                             "] frames/s, or 0 for the server default");
    if (asked > options_.max_frames_per_second)
      throw ServiceError(
          ErrorCode::kInvalidArgument,
          "max_frames_per_second = " + std::to_string(asked) + ": this server allows at most " +
              std::to_string(options_.max_frames_per_second) + " frames/s (--max-snapshot-fps)");
    if (req->max_frames() < 0)
      throw ServiceError(ErrorCode::kInvalidArgument, "max_frames: must be >= 0");
    // A client that asks for parts gets none larger than it accepts nor than this server sends;
    // one that does not gets whole frames (and an error for a frame over the send limit).
    constexpr std::int64_t kMinPartBytes = 64 << 10;
    const std::int64_t asked_bytes = req->max_message_bytes();
    if (asked_bytes != 0 && asked_bytes < kMinPartBytes)
      throw ServiceError(ErrorCode::kInvalidArgument,
                         "max_message_bytes = " + std::to_string(asked_bytes) +
                             ": allowed 0 (whole frames) or at least " +
                             std::to_string(kMinPartBytes) + " bytes");
    const std::int64_t part_bytes = std::min(asked_bytes, options_.max_send_message_bytes);
    StreamSlot slot(*this, ctx, "StreamSnapshots");
    const double fps =
        asked > 0 ? asked
                  : std::min(options_.default_frames_per_second, options_.max_frames_per_second);
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / fps));
    // Streams with the same selection and encoding share their encoded frames.
    v1::StreamSnapshotsRequest shape = *req;
    shape.clear_max_frames_per_second();
    shape.clear_max_frames();
    shape.clear_stop_when_idle();
    shape.clear_max_message_bytes();  // parts are cut per stream from the shared frame
    const std::string cache_key = shape.SerializeAsString();
    std::uint64_t sent_version = 0;
    std::int64_t sent_step = -1;
    int sent = 0;
    auto next_send = std::chrono::steady_clock::now();
    for (;;) {
      if (ctx->IsCancelled()) return Status::CANCELLED;
      const bool closing = manager_.closed();
      const FrameView fv = manager_.latest_frame(req->run_id());
      const bool fresh = fv.frame && fv.frame->step != sent_step;
      if (fresh) {
        // Only the newest frame is ever sent; the ones in between are dropped and counted.
        const auto shared = encoded_frame(cache_key, fv.frame, [&] {
          const std::vector<std::uint32_t> idx = select_particles(*fv.frame, sel, {fv.periodic});
          v1::Frame m;
          encode_frame(*fv.frame, idx, req->encoding(), req->include_velocities(), &m);
          m.set_drum_diameter(fv.drum_diameter);
          m.set_drum_length(fv.drum_length);
          return m;
        });
        v1::Frame msg = *shared;
        if (sent > 0 && fv.version > sent_version + 1)
          msg.set_frames_dropped(fv.version - sent_version - 1);
        if (asked_bytes == 0) {
          msg.set_parts(1);
          check_send_size(msg,
                          "ask for a fraction, a slab, some species, uint16 positions, or the "
                          "frame in parts (max_message_bytes)");
          if (!slot.write(writer, msg)) return Status::CANCELLED;
        } else {
          for (const v1::Frame& part :
               split_frame(std::move(msg), static_cast<std::size_t>(part_bytes)))
            if (!slot.write(writer, part)) return Status::CANCELLED;
        }
        sent_version = fv.version;
        sent_step = fv.frame->step;
        ++sent;
        if (req->max_frames() > 0 && sent >= req->max_frames()) return Status::OK;
        next_send = std::max(next_send + period, std::chrono::steady_clock::now());
      }
      if (!fresh && stream_done(fv.state, req->stop_when_idle())) return Status::OK;
      if (!fresh && closing) return shutting_down();
      // Rate cap: sleep until the next slot, in short pieces so cancellation is noticed.
      while (std::chrono::steady_clock::now() < next_send) {
        if (ctx->IsCancelled()) return Status::CANCELLED;
        if (manager_.closed()) break;  // the loop's top ends the stream (shutting down)
        std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
            next_send - std::chrono::steady_clock::now(), options_.poll));
      }
      if (!fresh) {
        const RunCursor c = manager_.cursor(req->run_id());
        if (c.sample_version == fv.version)
          manager_.wait_for_change(req->run_id(), c, options_.poll);
      }
    }
  });
}

Status GrancylService::GetEvents(ServerContext* ctx, const v1::GetEventsRequest* req,
                                 v1::GetEventsResponse* resp) {
  return guarded(ctx, "GetEvents", [&] {
    require_run_id(req->run_id());
    if (req->max_events() < 0)
      throw ServiceError(ErrorCode::kInvalidArgument, "max_events: must be >= 0");
    const std::vector<EventRecord> batch =
        manager_.events(req->run_id(), req->after_seq(), bounded_read(req->max_events()));
    const bool cut = fill_page(
        *resp->mutable_events(), batch, [](const EventRecord& e, v1::Event* m) { to_proto(e, m); },
        0, client_budget());
    resp->set_truncated(cut || more_than_read(batch.size(), req->max_events()));
    return Status::OK;
  });
}

Status GrancylService::WatchEvents(ServerContext* ctx, const v1::WatchEventsRequest* req,
                                   grpc::ServerWriter<v1::Event>* writer) {
  return guarded(ctx, "WatchEvents", [&]() -> Status {
    require_run_id(req->run_id());
    StreamSlot slot(*this, ctx, "WatchEvents");
    std::int64_t after = req->after_seq();
    constexpr std::int64_t kBatch = 256;
    for (;;) {
      if (ctx->IsCancelled()) return Status::CANCELLED;
      const bool closing = manager_.closed();
      const RunCursor seen = manager_.cursor(req->run_id());
      const std::vector<EventRecord> batch = manager_.events(req->run_id(), after, kBatch);
      for (const EventRecord& e : batch) {
        v1::Event msg;
        to_proto(e, &msg);
        if (!slot.write(writer, msg)) return Status::CANCELLED;
        after = e.seq;
      }
      if (static_cast<std::int64_t>(batch.size()) == kBatch) continue;
      if (after >= seen.last_event_seq && stream_done(seen.state, req->stop_when_idle()))
        return Status::OK;
      if (closing) return shutting_down();
      manager_.wait_for_change(req->run_id(), seen, options_.poll);
    }
  });
}

Status GrancylService::ListArtifacts(ServerContext* ctx, const v1::ListArtifactsRequest* req,
                                     v1::ListArtifactsResponse* resp) {
  return guarded(ctx, "ListArtifacts", [&] {
    require_run_id(req->run_id());
    for (const ArtifactInfo& a : list_artifacts(manager_.run_dir(req->run_id())))
      to_proto(a, resp->add_artifacts());
    return Status::OK;
  });
}

Status GrancylService::FetchArtifact(ServerContext* ctx, const v1::FetchArtifactRequest* req,
                                     grpc::ServerWriter<v1::ArtifactChunk>* writer) {
  return guarded(ctx, "FetchArtifact", [&]() -> Status {
    require_run_id(req->run_id());
    const std::filesystem::path dir = manager_.run_dir(req->run_id());
    const ArtifactReader file(dir, req->name());
    const ArtifactInfo& info = file.info();
    if (!req->if_match().empty() && req->if_match() != info.etag)
      throw ServiceError(ErrorCode::kFailedPrecondition,
                         "artifact '" + info.name + "' changed since etag " + req->if_match() +
                             " (now " + info.etag + "); restart the download from offset 0");
    if (req->offset() < 0 || req->length() < 0 || req->chunk_size() < 0)
      throw ServiceError(ErrorCode::kInvalidArgument, "offset, length and chunk_size must be >= 0");
    if (req->offset() > info.size)
      throw ServiceError(ErrorCode::kOutOfRange, "offset " + std::to_string(req->offset()) +
                                                     " is past the end of '" + info.name + "' (" +
                                                     std::to_string(info.size) + " bytes)");
    StreamSlot slot(*this, ctx, "FetchArtifact");
    // A chunk plus its few header fields always fits the send limit.
    const std::int64_t chunk = std::min<std::int64_t>(
        req->chunk_size() > 0 ? std::min(req->chunk_size(), options_.max_chunk_bytes)
                              : options_.default_chunk_bytes,
        options_.max_send_message_bytes - 1024);
    const std::int64_t end =
        req->length() > 0 ? std::min(info.size, req->offset() + req->length()) : info.size;
    std::int64_t pos = req->offset();
    do {
      if (ctx->IsCancelled()) return Status::CANCELLED;
      // A file written in place while it is sent (a running run's time series) would arrive
      // torn under one etag: stop instead (ABORTED, the code for "retry from the start").
      std::string data = file.read(pos, std::min(chunk, end - pos));
      const std::string now = file.current_etag();
      if (now != info.etag || (data.empty() && pos < end))
        throw ServiceError(ErrorCode::kAborted,
                           "artifact '" + info.name + "' changed during the download (etag " +
                               info.etag + ", now " + now +
                               "); fetch it again from offset 0 (a running run's files change "
                               "at every sample: pause it, or fetch a checkpoint)");
      v1::ArtifactChunk msg;
      msg.set_offset(pos);
      msg.set_total_size(info.size);
      msg.set_etag(info.etag);
      pos += static_cast<std::int64_t>(data.size());
      const bool last = pos >= end;
      msg.set_data(std::move(data));
      msg.set_last(last);
      if (!slot.write(writer, msg)) return Status::CANCELLED;
      if (last) break;
    } while (true);
    return Status::OK;
  });
}

}  // namespace grancyl::server
