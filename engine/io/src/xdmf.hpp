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
  std::string h5_name;  // file name of the HDF5 file, relative to the sidecar
  std::size_t particles = 0;
  std::vector<double> times;  // one per frame
  bool velocities = true;
};

// HDF5 path of the per-frame view of an element ("/xdmf/position/3"): a virtual dataset the
// H5MD writer makes, so the sidecar can name each frame's data without hyperslabs.
std::string frame_view(const std::string& element, std::size_t frame);

std::string xdmf_text(const XdmfLayout& layout);
// Writes "<h5 file>.xmf" via a temporary file and a rename; throws WriteError.
void write_xdmf(const std::filesystem::path& h5_file, const XdmfLayout& layout);
// Adds the layout's last frame to the sidecar in place (or writes it whole when it is missing
// or not as expected).
void append_xdmf_frame(const std::filesystem::path& h5_file, const XdmfLayout& layout);

}  // namespace grancyl::io::detail
