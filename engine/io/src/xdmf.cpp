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

// One frame's slice of a [frames, n(, 3)] dataset.
void hyperslab(std::ostringstream& o, const XdmfLayout& l, std::size_t frame,
               const std::string& element, bool vector, const char* number_type, int precision) {
  const std::size_t n = l.particles, f = l.times.size();
  const std::string row = vector ? std::to_string(n) + " 3" : std::to_string(n);
  o << "        <DataItem ItemType=\"HyperSlab\" Dimensions=\"" << row << "\">\n";
  if (vector) {
    o << "          <DataItem Dimensions=\"3 3\" Format=\"XML\">" << frame << " 0 0 1 1 1 1 " << n
      << " 3</DataItem>\n";
  } else {
    o << "          <DataItem Dimensions=\"3 2\" Format=\"XML\">" << frame << " 0 1 1 1 " << n
      << "</DataItem>\n";
  }
  o << "          <DataItem Dimensions=\"" << f << " " << row << "\" NumberType=\"" << number_type
    << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << escape(l.h5_name) << ":"
    << l.group << "/" << element << "/value</DataItem>\n";
  o << "        </DataItem>\n";
}

void attribute(std::ostringstream& o, const XdmfLayout& l, std::size_t frame, const char* name,
               bool vector, const char* number_type, int precision) {
  o << "      <Attribute Name=\"" << name << "\" AttributeType=\""
    << (vector ? "Vector" : "Scalar") << "\" Center=\"Node\">\n";
  hyperslab(o, l, frame, name, vector, number_type, precision);
  o << "      </Attribute>\n";
}

}  // namespace

std::string xdmf_text(const XdmfLayout& l) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf Version=\"2.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n  <Domain>\n"
    << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < l.times.size(); ++k) {
    o << "    <Grid Name=\"frame " << k << "\" GridType=\"Uniform\">\n"
      << "      <Time Value=\"" << num(l.times[k]) << "\"/>\n"
      << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << l.particles
      << "\" NodesPerElement=\"1\"/>\n"
      << "      <Geometry GeometryType=\"XYZ\">\n";
    hyperslab(o, l, k, "position", true, "Float", 4);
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
