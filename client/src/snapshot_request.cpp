#include "snapshot_request.hpp"

#include <cmath>
#include <cstdlib>

#include "exit_codes.hpp"
#include "frame_decode.hpp"

namespace grancyl::client {

namespace v1 = grancyl::v1;

namespace {

bool parse_number(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(out);
}

}  // namespace

std::pair<double, double> parse_slab(const std::string& text) {
  const auto colon = text.find(':');
  double z0 = 0, z1 = 0;
  if (colon == std::string::npos || !parse_number(text.substr(0, colon), z0) ||
      !parse_number(text.substr(colon + 1), z1) || !(z0 < z1))
    throw ClientError(ExitCode::kUsage, "--slab " + text +
                                            ": give the axial range as z0:z1 with z0 < z1, "
                                            "e.g. --slab 10:20");
  return {z0, z1};
}

v1::StreamSnapshotsRequest snapshot_request(const SnapshotArgs& a) {
  v1::StreamSnapshotsRequest req;
  req.set_run_id(a.run_id);
  req.set_max_frames(1);
  req.set_include_velocities(true);
  req.set_stop_when_idle(true);
  req.set_encoding(v1::POSITION_ENCODING_FLOAT32);
  req.set_max_message_bytes(kFramePartBytes);  // joined by read_whole_frame
  if (a.fraction) {
    if (!(*a.fraction > 0 && *a.fraction <= 1))
      throw ClientError(ExitCode::kUsage, "--fraction " + std::to_string(*a.fraction) +
                                              ": give a fraction in (0, 1], e.g. 0.1");
    req.set_fraction(*a.fraction);
  }
  if (!a.species.empty()) {
    if (a.species == "small")
      req.add_species(v1::SPECIES_SMALL);
    else if (a.species == "big")
      req.add_species(v1::SPECIES_BIG);
    else
      throw ClientError(ExitCode::kUsage, "--species " + a.species + ": use small or big");
  }
  if (!a.slab.empty()) {
    const auto [z0, z1] = parse_slab(a.slab);
    req.mutable_slab()->set_z_min(z0);
    req.mutable_slab()->set_z_max(z1);
  }
  return req;
}

}  // namespace grancyl::client
