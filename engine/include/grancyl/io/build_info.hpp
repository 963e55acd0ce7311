// Which program wrote a file, and when: stored in every checkpoint and snapshot file.
#pragma once

#include <string>
#include <string_view>

namespace grancyl::io {

std::string_view version();   // project version, "0.1.0"
std::string_view build_id();  // version, git commit, compiler and build type of this build
std::string utc_now();        // the time now as ISO 8601 UTC to the second, "2026-12-21T12:00:00Z"

}  // namespace grancyl::io
