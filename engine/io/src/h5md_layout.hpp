// Where grancyl's snapshot files keep their particle data (docs/h5md.md): one H5MD particle
// group, "all". Shared by the writer and the salvage of damaged files.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace grancyl::io::detail {

inline constexpr const char* kH5mdGroup = "/particles/all";

// "/particles/all/<name>", e.g. h5md_element("position/value").
inline std::string h5md_element(const char* name) {
  return std::string(kH5mdGroup) + "/" + name;
}

// A row of n xyz triples (position/value, velocity/value) as three arrays.
template <class T>
void split_xyz(const std::vector<T>& xyz, std::size_t n, std::vector<T>& x, std::vector<T>& y,
               std::vector<T>& z) {
  x.resize(n);
  y.resize(n);
  z.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = xyz[3 * i];
    y[i] = xyz[3 * i + 1];
    z[i] = xyz[3 * i + 2];
  }
}

}  // namespace grancyl::io::detail
