#include "scene_geometry.hpp"

#include <toml++/toml.h>

#include <stdexcept>
#include <string>

namespace grancyl::client {

SceneGeometry scene_geometry(std::string_view toml_text) {
  SceneGeometry g;
  toml::table t;
  try {
    t = toml::parse(toml_text);
  } catch (const toml::parse_error& e) {
    throw std::runtime_error("scene TOML does not parse: " + std::string(e.description()));
  }
  g.drum_diameter = t["drum"]["diameter"].value_or(g.drum_diameter);
  g.drum_length = t["drum"]["length"].value_or(g.drum_length);
  g.axial_bin = t["output"]["axial_bin"].value_or(g.axial_bin);
  g.radial_bin = t["output"]["radial_bin"].value_or(g.radial_bin);
  g.b = t["fill"]["b"].value_or(g.b);
  g.periodic = t["drum"]["periodic"].value_or(g.periodic);
  return g;
}

}  // namespace grancyl::client
