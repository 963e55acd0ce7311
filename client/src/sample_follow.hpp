// Following a run's samples live: shared by `watch` and `submit --wait`.
#pragma once

#include <cstdio>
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

}  // namespace grancyl::client
