// The physics-relevant settings of a scene as flat "key = value" pairs. A checkpoint stores
// them and a restart compares them, so a resumed run provably integrates the same equations;
// the keys follow the scene file's tables (docs/checkpoint.md).
#pragma once

#include <string>
#include <vector>

#include "grancyl/scene.hpp"

namespace grancyl::io {

struct SceneField {
  std::string key;    // e.g. "force.k_n"
  std::string value;  // shortest text that reads back to the same bits ("1000", "0.005")
  bool operator==(const SceneField&) const = default;
};

// Every setting except those that do not change the trajectory: name, revolutions, threads
// and output.*. An explicit particle list becomes one entry (count and a hash of its bits).
std::vector<SceneField> physics_fields(const Scene& scene);

// "key = value" lines and back (the form stored in checkpoints).
std::string fields_to_text(const std::vector<SceneField>& fields);
std::vector<SceneField> fields_from_text(const std::string& text);

// Finds the first key whose value differs, or that one side lacks; false when they agree.
struct FieldDifference {
  std::string key, left, right;  // a value absent on one side reads "(absent)"
};
bool first_difference(const std::vector<SceneField>& left, const std::vector<SceneField>& right,
                      FieldDifference& out);

}  // namespace grancyl::io
