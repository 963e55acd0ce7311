// A run's samples: following them live (`watch`, `submit --wait`) and reading the stored ones
// page by page (`status`, `plot`).
#pragma once

#include <cstdio>
#include <functional>
#include <string>

#include "connection.hpp"

namespace grancyl::client {

struct FollowResult {
  grancyl::v1::RunInfo run;  // as it was when following stopped
  bool interrupted = false;  // Ctrl-C: the run itself was left alone
};

// Prints one line per sample on `out` (a progress bar redrawn in place if `out` is a terminal,
// one JSON object per line with --json) from the latest stored sample on, until the run ends
// or the user interrupts.
FollowResult follow_samples(Connection& c, const std::string& run_id, std::FILE* out);

// Calls `each` for every stored sample, oldest first, `page` at a time (a response also stops
// before 4 MiB); without the axial and radial profiles unless `profiles`.
void for_each_stored_sample(Connection& c, const std::string& run_id, bool profiles, int page,
                            const std::function<void(const grancyl::v1::Sample&)>& each);

}  // namespace grancyl::client
