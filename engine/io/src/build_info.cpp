#include "grancyl/io/build_info.hpp"

#include <ctime>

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

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm t{};
  gmtime_r(&now, &t);  // gmtime_r, not gmtime: the daemon's threads share no static buffer
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &t);
  return buf;
}

}  // namespace grancyl::io
