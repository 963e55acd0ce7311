#include "xdmf.hpp"

#include <charconv>
#include <fstream>
#include <sstream>
#include <system_error>

#include "grancyl/io/errors.hpp"

namespace grancyl::io::detail {

namespace {

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

// One frame of an element: a plain dataset (a virtual view into the element's value, see
// h5md_writer.cpp). Xdmf3, behind ParaView's newer readers, indexes HyperSlab items in
// Fortran order, so the sidecar uses no hyperslabs at all.
void data_item(std::ostringstream& o, const XdmfLayout& l, std::size_t frame,
               const std::string& element, bool vector, const char* number_type, int precision) {
  const std::string dims =
      vector ? std::to_string(l.particles) + " 3" : std::to_string(l.particles);
  o << "        <DataItem Dimensions=\"" << dims << "\" NumberType=\"" << number_type
    << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << escape(l.h5_name) << ":"
    << frame_view(element, frame) << "</DataItem>\n";
}

void attribute(std::ostringstream& o, const XdmfLayout& l, std::size_t frame, const char* name,
               bool vector, const char* number_type, int precision) {
  o << "      <Attribute Name=\"" << name << "\" AttributeType=\""
    << (vector ? "Vector" : "Scalar") << "\" Center=\"Node\">\n";
  data_item(o, l, frame, name, vector, number_type, precision);
  o << "      </Attribute>\n";
}

}  // namespace

std::string frame_view(const std::string& element, std::size_t frame) {
  return "/xdmf/" + element + "/" + std::to_string(frame);
}

std::string xdmf_text(const XdmfLayout& l) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf Version=\"2.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n  <Domain>\n"
    << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < l.times.size(); ++k) {
    o << "    <Grid Name=\"frame " << k << "\" GridType=\"Uniform\">\n"
      << "      <Time Value=\"" << num(l.times[k]) << "\"/>\n"
      << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << l.particles
      << "\" NodesPerElement=\"1\">\n"
      << "        <DataItem Dimensions=\"" << l.particles
      << " 1\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">" << escape(l.h5_name)
      << ":/xdmf/connectivity</DataItem>\n"
      << "      </Topology>\n"
      << "      <Geometry GeometryType=\"XYZ\">\n";
    data_item(o, l, k, "position", true, "Float", 4);
    o << "      </Geometry>\n";
    if (l.velocities) attribute(o, l, k, "velocity", true, "Float", 4);
    attribute(o, l, k, "species", false, "UChar", 1);
    attribute(o, l, k, "diameter", false, "Float", 4);
    attribute(o, l, k, "id", false, "Int", 4);
    o << "    </Grid>\n";
  }
  o << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return o.str();
}

void write_xdmf(const std::filesystem::path& h5_file, const XdmfLayout& layout) {
  std::filesystem::path target = h5_file;
  target += ".xmf";
  std::filesystem::path tmp = target;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << xdmf_text(layout);
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw WriteError(target, "cannot write the XDMF sidecar");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) throw WriteError(target, "cannot rename the XDMF sidecar: " + ec.message());
}

}  // namespace grancyl::io::detail
