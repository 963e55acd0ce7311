#include "run_outputs.hpp"

#include <spdlog/spdlog.h>

#include <numbers>
#include <system_error>

#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/errors.hpp"
#include "grancyl/io/salvage.hpp"

namespace grancyl::server {
namespace fs = std::filesystem;

// A Frame of the state in a checkpoint (a run that finished right after a restart has taken
// no sample of its own).
std::shared_ptr<const Frame> frame_from_checkpoint(const fs::path& file) {
  const SimulationState st = io::read_checkpoint_unchecked(file);
  return std::make_shared<Frame>(
      io::make_frame(st.particles, st.step, st.time, st.phase / (2 * std::numbers::pi), st.grow));
}

// A run without a checkpoint starts again from step 0. Whatever an earlier attempt that was
// killed before its first checkpoint appended to the time series and the snapshots must go,
// or its rows at step 0 would stay in front of the new ones.
void discard_outputs_without_checkpoint(const fs::path& dir) {
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(dir / "checkpoints", ec)) {
    const std::string name = f.path().filename().string();
    if (name.starts_with("ckpt-") && name.ends_with(".h5")) return;
  }
  for (const char* name : {"timeseries.h5", "snapshots.h5", "snapshots.h5.xmf"}) {
    if (fs::remove(dir / name, ec))
      spdlog::info("{}: removed {} of an attempt without a checkpoint", dir.string(), name);
  }
}

// An output file a crash left damaged, so that RunDriver cannot reopen or append to it, is
// moved to "<file>.damaged" (or .damaged.2, ...: io::damaged_name) and the frames or rows that
// still read are copied into a new file at its name (io::salvage_snapshots / salvage_timeseries),
// which the run then continues; checkpoints and the scene are never touched. Returns what was
// done, or nullopt if `file` is not such an output or could not be moved.
std::optional<std::string> set_aside_damaged_output(const fs::path& dir, const fs::path& file,
                                                    std::string_view then, std::string* why_not) {
  const auto refuse = [&](std::string why) -> std::optional<std::string> {
    if (why_not) *why_not = std::move(why);
    return std::nullopt;
  };
  const std::string name = file.filename().string();
  if (file.parent_path().lexically_normal() != dir.lexically_normal() ||
      (name != "snapshots.h5" && name != "timeseries.h5"))
    return refuse(file.string() + " is not one of the run's output files");
  if (std::error_code ec; !fs::exists(file, ec)) return refuse(file.string() + " does not exist");
  try {
    const bool snapshots = name == "snapshots.h5";
    spdlog::info("{}: {} is damaged; copying what still reads of it into a new file", dir.string(),
                 name);
    const io::SalvageReport s =
        snapshots ? io::salvage_snapshots(file) : io::salvage_timeseries(file);
    return name + " is damaged (most likely by a daemon that stopped mid-write); " +
           s.describe(snapshots ? "frame" : "row") + "; " + std::string(then);
  } catch (const std::exception& e) {
    spdlog::warn("{}: cannot set {} aside: {}", dir.string(), name, e.what());
    return refuse(e.what());
  }
}

// The output file ("snapshots.h5", "timeseries.h5") a RunDriver write error names, if the
// error is the file's own (damage) rather than the environment's (space, permissions).
std::optional<std::string> damaged_output_named(const std::string& error, const fs::path& dir) {
  if (io::environment_error(error)) return std::nullopt;
  for (const char* name : {"snapshots.h5", "timeseries.h5"})
    if (error.find((dir / name).string() + ":") != std::string::npos) return std::string(name);
  return std::nullopt;
}

}  // namespace grancyl::server
