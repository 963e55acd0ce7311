// Which program wrote a file: stored in every checkpoint and snapshot file.
#pragma once

#include <string_view>

namespace grancyl::io {

std::string_view version();   // project version, "0.1.0"
std::string_view build_id();  // version, git commit, compiler and build type of this build

}  // namespace grancyl::io
