// SubmitRun's scene input (TOML text and/or grancyl.v1.SceneConfig) -> a validated Scene.
// The one place where the API's scene becomes the engine's; validation is the engine's own
// validate_scene, so the API refuses exactly what scene files refuse.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "grancyl/scene.hpp"
#include "grancyl/v1/grancyl.pb.h"

namespace grancyl::server {

// Copies every field that is set in `c` onto `s` (see the overlay rules in grancyl.proto).
void apply_scene_config(const grancyl::v1::SceneConfig& c, Scene& s);

// The grancyl.v1 field path of a scene-file key: "forces.gamma_s_sb" ->
// "scene.force.gamma_s.small_big", "particles[3].r" -> "scene.fill.particles[3].r".
std::string proto_field_of_scene_key(std::string_view key);

// Base scene (parsed scene_toml, else default_scene()), overlaid with the structured scene,
// fill.from_file resolved as "<run-id>/<artifact>" under runs_dir, then validated.
// Throws ServiceError(kInvalidArgument) whose message starts with the offending field.
Scene scene_from_request(const grancyl::v1::SubmitRunRequest& req,
                         const std::filesystem::path& runs_dir);

}  // namespace grancyl::server
