// A run directory's output files after a crash: which are damaged, which an attempt without a
// checkpoint left behind, and the state a checkpoint holds.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "grancyl/io/engine_frame.hpp"

namespace grancyl::server {

// A Frame of the state in a checkpoint (a run that finished right after a restart has taken
// no sample of its own).
std::shared_ptr<const Frame> frame_from_checkpoint(const std::filesystem::path& file);

// A run without a checkpoint starts again from step 0. Whatever an earlier attempt that was
// killed before its first checkpoint appended to the time series and the snapshots must go,
// or its rows at step 0 would stay in front of the new ones.
void discard_outputs_without_checkpoint(const std::filesystem::path& dir);

// An output file a crash left damaged, so that RunDriver cannot reopen or append to it, is
// moved to "<file>.damaged" (or .damaged.2, ...) and what still reads of it is copied into a
// new file at its name (io/salvage.hpp), which the run continues; checkpoints and the scene are
// never touched. Returns what was done, or nullopt if `file` is not such an output.
// `then` ends the returned message: what becomes of the run ("the run goes on"). When nothing
// was done, `why_not` (if given) says why.
std::optional<std::string> set_aside_damaged_output(const std::filesystem::path& dir,
                                                    const std::filesystem::path& file,
                                                    std::string_view then = "the run goes on",
                                                    std::string* why_not = nullptr);

// The output file ("snapshots.h5", "timeseries.h5") a RunDriver write error names, if the
// error is the file's own (damage) rather than the environment's (space, permissions).
std::optional<std::string> damaged_output_named(const std::string& error,
                                                const std::filesystem::path& dir);

}  // namespace grancyl::server
