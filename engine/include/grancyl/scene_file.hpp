// Scene files: the TOML form of a Scene (schema in docs/scene-file.md). This is the one
// boundary where untrusted input becomes a Scene, so everything is checked here: unknown
// keys, wrong types, non-finite numbers, ranges and particles that cannot fit. Physics
// code can then assume a valid Scene. validate_scene is also applied by grancyld to scenes
// built from protobuf, so both paths reject the same things with the same messages.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "grancyl/scene.hpp"

namespace grancyl {

// A rejected scene. what() is a complete message for a user, e.g.
//   "scene.toml: fill.rho = 0.9: allowed range (0, 0.7]"
// and key() the dotted path of the offending setting ("fill.rho", "particles[3].r"), empty
// when no single key is to blame (TOML syntax error, unreadable file).
class SceneError : public std::runtime_error {
 public:
  SceneError(std::string key, const std::string& message);
  const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

// Parses and validates a scene. Keys left out take the values of default_scene(); `source`
// names the text in messages (a file name, "<request>").
Scene parse_scene(std::string_view toml_text, std::string_view source = "<string>");

// Reads and parses a scene file. A relative fill.from_file is taken relative to the scene
// file's directory, so a scene and the checkpoint it starts from can move together.
Scene load_scene_file(const std::filesystem::path& path);

// " (line 12)" when `key` ("fill.from_file") is set in the scene file, else "": for errors
// found after the scene was read, such as a fill.from_file that cannot be loaded.
std::string scene_file_line_note(const std::filesystem::path& path, const std::string& key);

// Writes every field of the scene, so that parse_scene(scene_to_toml(s)) == s bit for bit
// (doubles are printed in their shortest exact form). The scene should be valid; an invalid
// one is still written, but parsing it back will fail.
std::string scene_to_toml(const Scene& scene);

// Throws SceneError (key and allowed range, no source prefix) if the scene is not valid.
void validate_scene(const Scene& scene);

}  // namespace grancyl
