// Checkpoints: everything a Simulation needs to continue bit for bit, in one HDF5 file
// (layout in docs/checkpoint.md). Files are written to "<file>.tmp", synced and renamed into
// place, so a crash or a full disk never leaves a half-written checkpoint under a real name.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grancyl/io/build_info.hpp"
#include "grancyl/io/errors.hpp"
#include "grancyl/io/scene_fields.hpp"
#include "grancyl/scene.hpp"
#include "grancyl/simulation.hpp"

namespace grancyl::io {

// Bumped whenever the layout changes; a checkpoint of another version is refused.
inline constexpr int kCheckpointFormatVersion = 1;

// Throws WriteError (the target, if it existed, is left as it was).
// `samples_taken`: the run driver's count of samples so far (kept in /run, optional).
void write_checkpoint(const std::filesystem::path& file, const SimulationState& state,
                      const Scene& scene, std::string_view scene_toml,
                      std::optional<std::int64_t> samples_taken = {});

// Reads a checkpoint written for `expected`'s physics. Throws FileFormatError for a damaged or
// foreign file, CheckpointMismatch for another format version or a differing physics setting.
SimulationState read_checkpoint(const std::filesystem::path& file, const Scene& expected);

// The same without comparing against a scene (inspection and analysis tools); still refuses
// another format version.
SimulationState read_checkpoint_unchecked(const std::filesystem::path& file);

// Whether the file is an HDF5 file that says it is a grancyl checkpoint (its `format`
// attribute); false for anything else, a file that does not open included. Reads no data, so
// a damaged checkpoint is still one: reading it then says what is wrong.
bool is_checkpoint_file(const std::filesystem::path& file);

// What a checkpoint holds besides the arrays (cheap: reads no particle data). For another
// format version only format_version is filled in.
struct CheckpointInfo {
  int format_version = 0;
  std::string build_id;
  std::string created;              // UTC, ISO 8601
  std::string scene_toml;           // the scene file text given to write_checkpoint
  std::vector<SceneField> physics;  // what read_checkpoint compares
  std::int64_t step = 0;
  double time = 0, omega = 0, phase = 0, grow = 1;
  std::size_t particles = 0, contacts = 0;
  std::optional<std::int64_t> samples_taken;  // the run driver's, when the file has it
};
CheckpointInfo read_checkpoint_info(const std::filesystem::path& file);

// The stored scene file text, and the Scene parsed from it (parse_scene of scene_file.hpp).
std::string read_checkpoint_scene_toml(const std::filesystem::path& file);
Scene read_checkpoint_scene(const std::filesystem::path& file);

// Numbered checkpoints in a run directory: ckpt-<step, 12 digits>.h5, the newest `keep` kept.
class CheckpointRotation {
 public:
  explicit CheckpointRotation(std::filesystem::path dir, int keep = 3);

  const std::filesystem::path& dir() const { return dir_; }
  int keep() const { return keep_; }
  std::filesystem::path path_for(std::int64_t step) const;

  // Writes the state's checkpoint, then removes all but the newest `keep`. Returns its path.
  std::filesystem::path write(const SimulationState& state, const Scene& scene,
                              std::string_view scene_toml,
                              std::optional<std::int64_t> samples_taken = {}) const;

  // Checkpoint files present, oldest step first.
  std::vector<std::filesystem::path> list() const;

  struct Found {
    std::filesystem::path file;
    SimulationState state;
    std::vector<std::string> skipped;  // newer files that could not be read, with the reason
    std::vector<std::filesystem::path> skipped_files;  // those files, newest first
  };
  // The newest checkpoint that reads cleanly, falling back past damaged or truncated ones.
  // A readable checkpoint that mismatches `expected` throws CheckpointMismatch rather than
  // silently resuming from an older one. nullopt: no usable checkpoint.
  std::optional<Found> newest_readable(const Scene& expected) const;

  // Leaves `file` out of the rotation from now on: never counted among the newest `keep`,
  // never removed. For a newer checkpoint a resume had to skip: it would otherwise outrank
  // every new one and get them pruned; left in place (not renamed) since it may be only
  // unreadable for now (permissions, a lock).
  void ignore(const std::filesystem::path& file);

  // Removes all but the newest `keep` checkpoints and stray "*.h5.tmp" files.
  void prune() const;

 private:
  std::filesystem::path dir_;
  std::vector<std::filesystem::path> ignored_;
  int keep_;
};

}  // namespace grancyl::io
