// The XDMF sidecar of a snapshot file: XML that points ParaView at the HDF5 datasets, one
// Grid per frame in a temporal collection. It holds no data, so it is cheap to rewrite after
// every frame.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace grancyl::io::detail {

struct XdmfLayout {
  std::string h5_name;       // file name of the HDF5 file, relative to the sidecar
  std::string group;         // "/particles/all"
  std::size_t particles = 0;
  std::vector<double> times; // one per frame
  bool velocities = true;
};

std::string xdmf_text(const XdmfLayout& layout);
// Writes "<h5 file>.xmf" via a temporary file and a rename; throws WriteError.
void write_xdmf(const std::filesystem::path& h5_file, const XdmfLayout& layout);

}  // namespace grancyl::io::detail
