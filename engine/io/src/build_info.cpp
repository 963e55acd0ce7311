#include "grancyl/io/build_info.hpp"

// Both come from engine/io/CMakeLists.txt; the fallbacks keep a hand-built copy compiling.
#ifndef GRANCYL_VERSION
#define GRANCYL_VERSION "unknown"
#endif
#ifndef GRANCYL_BUILD_ID
#define GRANCYL_BUILD_ID "grancyl " GRANCYL_VERSION " (unknown build)"
#endif

namespace grancyl::io {

std::string_view version() {
  return GRANCYL_VERSION;
}
std::string_view build_id() {
  return GRANCYL_BUILD_ID;
}

}  // namespace grancyl::io
