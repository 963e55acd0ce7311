// The few scene settings the plots need, read from a run's canonical scene TOML. Keys left out
// take the engine's defaults (grancyl/scene.hpp).
#pragma once

#include <string_view>

namespace grancyl::client {

struct SceneGeometry {
  double drum_diameter = 30.0;  // drum.diameter
  double drum_length = 120.0;   // drum.length
  double axial_bin = 2.5;       // output.axial_bin
  double radial_bin = 1.0;      // output.radial_bin
  double b = 1.8;               // fill.b
  bool periodic = false;        // drum.periodic
};

// Throws std::runtime_error on TOML that does not parse.
SceneGeometry scene_geometry(std::string_view toml_text);

}  // namespace grancyl::client
