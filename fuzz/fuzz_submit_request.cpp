// grancyld's SubmitRun scene conversion on arbitrary SubmitRunRequest messages (TOML text
// and/or a structured SceneConfig): a validated Scene or ServiceError(kInvalidArgument),
// never a crash or another exception; an accepted scene must be one parse_scene accepts too.
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "errors.hpp"
#include "grancyl/fill.hpp"
#include "grancyl/scene_file.hpp"
#include "grancyl/v1/grancyl.pb.h"
#include "scene_convert.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  grancyl::v1::SubmitRunRequest req;
  if (!req.ParseFromArray(data, static_cast<int>(size))) return 0;
  static const std::filesystem::path runs = "/nonexistent-grancyl-fuzz-runs";
  grancyl::Scene scene;
  try {
    scene = grancyl::server::scene_from_request(req, runs);
  } catch (const grancyl::server::ServiceError& e) {
    if (e.code() != grancyl::server::ErrorCode::kInvalidArgument) {
      std::fprintf(stderr, "unexpected error code %d: %s\n", static_cast<int>(e.code()), e.what());
      std::abort();
    }
    return 0;
  }
  (void)grancyl::resolved_particle_count(scene);
  const std::string toml = grancyl::scene_to_toml(scene);
  try {
    (void)grancyl::parse_scene(toml, "canonical");
  } catch (const grancyl::SceneError& e) {
    std::fprintf(stderr, "accepted request gives a scene that does not parse: %s\n%s\n", e.what(),
                 toml.c_str());
    std::abort();
  }
  return 0;
}
