// parse_scene on arbitrary text: it must return a Scene or throw SceneError, nothing else
// (no crash, no other exception, no hang), and a scene it accepts must survive the round trip
// through scene_to_toml unchanged.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "grancyl/scene_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  grancyl::Scene scene;
  try {
    scene = grancyl::parse_scene(text, "fuzz.toml");
  } catch (const grancyl::SceneError&) {
    return 0;
  }
  const std::string once = grancyl::scene_to_toml(scene);
  std::string twice;
  try {
    twice = grancyl::scene_to_toml(grancyl::parse_scene(once, "round-trip.toml"));
  } catch (const grancyl::SceneError& e) {
    std::fprintf(stderr, "accepted scene does not parse back: %s\n%s\n", e.what(), once.c_str());
    std::abort();
  }
  if (twice != once) {
    std::fprintf(stderr, "round trip changed the scene:\n%s\n---\n%s\n", once.c_str(),
                 twice.c_str());
    std::abort();
  }
  return 0;
}
