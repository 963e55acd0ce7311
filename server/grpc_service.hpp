// grancyl.v1.Grancyl on top of RunManager. Handlers only translate: request -> domain call ->
// response, ServiceError -> grpc::Status (proto_convert.hpp). Streams poll the manager's change
// notifications and stop when the client goes away or the daemon shuts down; they never block
// a simulation (frames are read from RunDriver::latest_frame(), older ones are dropped).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "auth.hpp"
#include "grancyl/v1/grancyl.grpc.pb.h"
#include "run_manager.hpp"

namespace grancyl::server {

struct ServiceOptions {
  std::filesystem::path runs_dir;         // for fill.from_file references
  int max_streams = 64;                   // concurrent server streams; RESOURCE_EXHAUSTED beyond
  int max_streams_per_client = 16;        // per client address (peer without port); 0: no limit
  double default_frames_per_second = 10;  // StreamSnapshots without max_frames_per_second
  double max_frames_per_second = 60;  // highest rate a client may ask for (INVALID_ARGUMENT beyond)
  std::int64_t max_send_message_bytes = 64 << 20;  // responses larger than this are refused
  std::shared_ptr<const TokenAuth> auth;           // null: no token required
  // A stream whose client takes no message for this long is cancelled (its thread and slot
  // freed); 0: never.
  std::chrono::milliseconds stream_stall_timeout{std::chrono::seconds(120)};
  // gRPC clients accept 4 MiB messages by default: responses that can be cut (GetSamples,
  // artifact chunks, the SubmitRun echo) stay under this, so that a client built from the
  // .proto with no options set works.
  std::int64_t client_receive_bytes = 4 << 20;
  int default_chunk_bytes = 1 << 20;
  int max_chunk_bytes = (4 << 20) - (64 << 10);  // a chunk and its header under 4 MiB
  int default_page_size = 100;
  std::chrono::milliseconds poll{250};  // stream wake-up period (cancellation checks)
};

class GrancylService final : public grancyl::v1::Grancyl::Service {
 public:
  GrancylService(RunManager& manager, ServiceOptions options);
  ~GrancylService() override;
  GrancylService(const GrancylService&) = delete;
  GrancylService& operator=(const GrancylService&) = delete;

  grpc::Status SubmitRun(grpc::ServerContext*, const grancyl::v1::SubmitRunRequest*,
                         grancyl::v1::SubmitRunResponse*) override;
  grpc::Status StartRun(grpc::ServerContext*, const grancyl::v1::StartRunRequest*,
                        grancyl::v1::RunInfo*) override;
  grpc::Status PauseRun(grpc::ServerContext*, const grancyl::v1::PauseRunRequest*,
                        grancyl::v1::RunInfo*) override;
  grpc::Status ResumeRun(grpc::ServerContext*, const grancyl::v1::ResumeRunRequest*,
                         grancyl::v1::RunInfo*) override;
  grpc::Status CheckpointRun(grpc::ServerContext*, const grancyl::v1::CheckpointRunRequest*,
                             grancyl::v1::RunInfo*) override;
  grpc::Status CancelRun(grpc::ServerContext*, const grancyl::v1::CancelRunRequest*,
                         grancyl::v1::RunInfo*) override;
  grpc::Status SetOmega(grpc::ServerContext*, const grancyl::v1::SetOmegaRequest*,
                        grancyl::v1::RunInfo*) override;
  grpc::Status GetRun(grpc::ServerContext*, const grancyl::v1::GetRunRequest*,
                      grancyl::v1::RunInfo*) override;
  grpc::Status ListRuns(grpc::ServerContext*, const grancyl::v1::ListRunsRequest*,
                        grancyl::v1::ListRunsResponse*) override;
  grpc::Status GetSamples(grpc::ServerContext*, const grancyl::v1::GetSamplesRequest*,
                          grancyl::v1::GetSamplesResponse*) override;
  grpc::Status WatchSamples(grpc::ServerContext*, const grancyl::v1::WatchSamplesRequest*,
                            grpc::ServerWriter<grancyl::v1::Sample>*) override;
  grpc::Status StreamSnapshots(grpc::ServerContext*, const grancyl::v1::StreamSnapshotsRequest*,
                               grpc::ServerWriter<grancyl::v1::Frame>*) override;
  grpc::Status GetEvents(grpc::ServerContext*, const grancyl::v1::GetEventsRequest*,
                         grancyl::v1::GetEventsResponse*) override;
  grpc::Status WatchEvents(grpc::ServerContext*, const grancyl::v1::WatchEventsRequest*,
                           grpc::ServerWriter<grancyl::v1::Event>*) override;
  grpc::Status ListArtifacts(grpc::ServerContext*, const grancyl::v1::ListArtifactsRequest*,
                             grancyl::v1::ListArtifactsResponse*) override;
  grpc::Status FetchArtifact(grpc::ServerContext*, const grancyl::v1::FetchArtifactRequest*,
                             grpc::ServerWriter<grancyl::v1::ArtifactChunk>*) override;

 private:
  class StreamSlot;
  template <class F>
  grpc::Status guarded(grpc::ServerContext* ctx, const char* method, F&& body);
  // RESOURCE_EXHAUSTED if `m` is larger than --max-send-message-bytes.
  void check_send_size(const google::protobuf::Message& m, const std::string& hint) const;
  std::int64_t client_budget() const;  // bytes a cut response may take

  // Encoded frames shared by snapshot streams that ask for the same selection of the same
  // frame (a hundred viewers of one run cost one encoding a frame).
  std::shared_ptr<const grancyl::v1::Frame> encoded_frame(
      const std::string& key, const std::shared_ptr<const Frame>& frame,
      const std::function<grancyl::v1::Frame()>& encode);
  struct EncodedFrame {
    std::string key;
    std::shared_ptr<const Frame> frame;  // held, so that the pointer is never reused meanwhile
    std::shared_ptr<const grancyl::v1::Frame> msg;
  };

  RunManager& manager_;
  ServiceOptions options_;
  std::mutex frames_mu_;
  std::deque<EncodedFrame> frames_;  // newest first, a few dozen at most
  std::mutex streams_mu_;
  int streams_ = 0;                               // open server streams
  std::map<std::string, int> streams_by_client_;  // by peer address without port
  std::set<StreamSlot*> slots_;                   // open streams, for the stall monitor
  long dropped_streams_ = 0;
  bool stop_monitor_ = false;
  std::condition_variable monitor_cv_;
  std::thread monitor_;
};

}  // namespace grancyl::server
