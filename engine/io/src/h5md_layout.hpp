// Where grancyl's snapshot files keep their particle data (docs/h5md.md): one H5MD particle
// group, "all". Shared by the writer and the salvage of damaged files.
#pragma once

#include <string>

namespace grancyl::io::detail {

inline constexpr const char* kH5mdGroup = "/particles/all";

// "/particles/all/<name>", e.g. h5md_element("position/value").
inline std::string h5md_element(const char* name) {
  return std::string(kH5mdGroup) + "/" + name;
}

}  // namespace grancyl::io::detail
