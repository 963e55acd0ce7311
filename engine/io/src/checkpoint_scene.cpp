// Kept apart from checkpoint.cpp: only this needs the TOML parser (grancyl_scene_file).
#include "grancyl/io/checkpoint.hpp"
#include "grancyl/scene_file.hpp"

namespace grancyl::io {

Scene read_checkpoint_scene(const std::filesystem::path& file) {
  return parse_scene(read_checkpoint_scene_toml(file), file.string());
}

}  // namespace grancyl::io
