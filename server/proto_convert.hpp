// Translation between grancyld's domain types and grancyl.v1 messages, and from ServiceError
// to grpc::Status. No logic beyond field mapping and request validation.
#pragma once

#include <grpcpp/support/status.h>

#include <cstdint>
#include <vector>

#include "artifacts.hpp"
#include "errors.hpp"
#include "frame_filter.hpp"
#include "grancyl/run/run_driver.hpp"
#include "grancyl/v1/grancyl.pb.h"
#include "run_manager.hpp"
#include "run_registry.hpp"

namespace grancyl::server {

grpc::Status to_status(const ServiceError& e);

grancyl::v1::RunState to_proto(RunState s);
RunState from_proto(grancyl::v1::RunState s);  // INVALID_ARGUMENT for UNSPECIFIED / unknown

void to_proto(const RunView& v, bool include_scene, grancyl::v1::RunInfo* out);
void to_proto(const Sample& s, bool with_profiles, grancyl::v1::Sample* out);
void to_proto(const EventRecord& e, grancyl::v1::Event* out);
void to_proto(const ArtifactInfo& a, grancyl::v1::Artifact* out);

// Validates and converts the particle selection of a StreamSnapshots request.
FrameSelection selection_from(const grancyl::v1::StreamSnapshotsRequest& req);

// Fills `out` with the selected particles of `f` in the requested encoding.
void encode_frame(const Frame& f, const std::vector<std::uint32_t>& idx,
                  grancyl::v1::PositionEncoding encoding, bool include_velocities,
                  grancyl::v1::Frame* out);

// The run id of a request, checked. INVALID_ARGUMENT naming run_id.
void require_run_id(const std::string& id);

}  // namespace grancyl::server
