// The StreamSnapshots request behind `snapshot ID --out FILE [--fraction F] [--species S]
// [--slab z0:z1]`.
#pragma once

#include <utility>

#include "commands.hpp"
#include "grancyl/v1/grancyl.pb.h"

namespace grancyl::client {

// "10:20" -> {10, 20}; throws ClientError(kUsage) unless two numbers with z0 < z1.
std::pair<double, double> parse_slab(const std::string& text);

// One frame, float positions, velocities included; throws ClientError(kUsage) for a fraction
// outside (0, 1] or an unknown species.
grancyl::v1::StreamSnapshotsRequest snapshot_request(const SnapshotArgs& a);

}  // namespace grancyl::client
