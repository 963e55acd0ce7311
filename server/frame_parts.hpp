// A snapshot frame too large for one message, cut into consecutive parts: each carries the
// frame's header fields and the next run of particles, so that every message stays under the
// size a client accepts (gRPC's default is 4 MiB).
#pragma once

#include <cstddef>
#include <vector>

#include "grancyl/v1/grancyl.pb.h"

namespace grancyl::server {

// `whole` itself (part 0 of 1) if it fits `max_bytes`, else the fewest parts that each fit:
// particles [first, last) of the frame in order, header fields repeated, part / parts set.
// Throws std::length_error if a single particle with the header does not fit.
// Taken by value: a frame that fits is moved through, not copied.
std::vector<grancyl::v1::Frame> split_frame(grancyl::v1::Frame whole, std::size_t max_bytes);

}  // namespace grancyl::server
