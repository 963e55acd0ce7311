// Downsampling of snapshot frames for StreamSnapshots: which particles a client asked for,
// which ones are visible from outside the drum, position quantisation and the digest of a
// final state. Pure functions of a grancyl::Frame.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "grancyl/run/run_driver.hpp"

namespace grancyl::server {

struct FrameSelection {
  double fraction = 1.0;                          // keep this share of the particles, by id hash
  std::vector<std::uint8_t> species;              // empty: all species
  std::optional<std::pair<double, double>> slab;  // z range, inclusive
  std::vector<std::uint32_t> ids;                 // empty: all ids
  bool visible_only = false;
};

struct DrumShape {
  bool periodic = false;  // no end caps to see
};

// True for a stable `fraction` of ids (the same ids in every frame).
bool keep_by_fraction(std::uint32_t id, double fraction);

// Particles a viewer outside a transparent drum sees: within one own diameter of the bed's
// free surface (height map over x columns and z slices), of the curved wall, or of an end cap.
std::vector<bool> visible_particles(const Frame& f, const DrumShape& drum);

// Indices into the frame's arrays, in frame order.
std::vector<std::uint32_t> select_particles(const Frame& f, const FrameSelection& sel,
                                            const DrumShape& drum);

// Positions of the selected particles as uint16 per axis: value = origin + q * scale.
struct QuantisedPositions {
  std::array<double, 3> origin{};
  std::array<double, 3> scale{1, 1, 1};
  std::vector<std::uint16_t> xyz;  // x0 y0 z0 x1 ...
};
QuantisedPositions quantise_positions(const Frame& f, const std::vector<std::uint32_t>& idx);

// SHA-256 (hex) of the frame: step, then per particle in id order the id, float32 position,
// velocity and diameter and the species byte.
std::string frame_digest(const Frame& f);

}  // namespace grancyl::server
