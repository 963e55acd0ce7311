// Snapshot frames from the wire (grancyl.v1.Frame) to the engine's Frame, and what the plots
// compute from them.
#pragma once

#include "grancyl/observables.hpp"
#include "grancyl/records.hpp"
#include "grancyl/v1/grancyl.pb.h"

namespace grancyl::client {

struct DecodedFrame {
  Frame frame;  // positions decoded from either encoding
  double drum_diameter = 0, drum_length = 0;
  std::uint32_t total_particles = 0;
};

// Throws ClientError(kServer) if the arrays disagree in length.
DecodedFrame decode_frame(const grancyl::v1::Frame& wire);

// grancyl::surface_profile on the frame (unit columns, 2.5-wide axial slices).
SurfaceProfile surface_profile_of(const DecodedFrame& f);

}  // namespace grancyl::client
