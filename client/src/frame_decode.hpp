// Snapshot frames from the wire (grancyl.v1.Frame) to the engine's Frame, and what the plots
// compute from them.
#pragma once

#include <grpcpp/support/sync_stream.h>

#include <cstdint>

#include "grancyl/observables.hpp"
#include "grancyl/records.hpp"
#include "grancyl/v1/grancyl.pb.h"

namespace grancyl::client {

struct DecodedFrame {
  Frame frame;  // positions decoded from either encoding
  double drum_diameter = 0, drum_length = 0;
  std::uint32_t total_particles = 0;
};

// What StreamSnapshots calls ask for as max_message_bytes: larger frames come in parts (the
// server caps them at its own send limit), which read_whole_frame joins.
inline constexpr std::int64_t kFramePartBytes = 4 << 20;

// The next part of a frame the server sent in parts (Frame.part, Frame.parts) appended to
// `whole`, which holds parts 0 .. part - 1. Throws ClientError(kServer) if `part` is not that
// next part of the same frame.
void append_frame_part(grancyl::v1::Frame& whole, const grancyl::v1::Frame& part);

// Reads the next whole frame from a StreamSnapshots stream, joining its parts; false when the
// stream ends before a whole frame came (its Finish() then says why).
bool read_whole_frame(grpc::ClientReaderInterface<grancyl::v1::Frame>& reader,
                      grancyl::v1::Frame* whole);

// Throws ClientError(kServer) if the arrays disagree in length.
DecodedFrame decode_frame(const grancyl::v1::Frame& wire);

// grancyl::surface_profile on the frame (unit columns, 2.5-wide axial slices).
SurfaceProfile surface_profile_of(const DecodedFrame& f);

}  // namespace grancyl::client
