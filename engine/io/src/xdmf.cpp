#include "xdmf.hpp"

#include <charconv>
#include <fstream>
#include <sstream>
#include <string_view>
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
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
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
  o << "      <Attribute Name=\"" << name << "\" AttributeType=\"" << (vector ? "Vector" : "Scalar")
    << "\" Center=\"Node\">\n";
  data_item(o, l, frame, name, vector, number_type, precision);
  o << "      </Attribute>\n";
}

}  // namespace

std::string frame_view(const std::string& element, std::size_t frame) {
  return "/xdmf/" + element + "/" + std::to_string(frame);
}

namespace {

constexpr const char* kHeader =
    "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    "<Xdmf Version=\"2.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n  <Domain>\n"
    "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
constexpr std::string_view kTrailer = "    </Grid>\n  </Domain>\n</Xdmf>\n";

void grid(std::ostringstream& o, const XdmfLayout& l, std::size_t k) {
  o << "    <Grid Name=\"frame " << k << "\" GridType=\"Uniform\">\n"
    << "      <Time Value=\"" << num(l.times[k]) << "\"/>\n"
    << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << l.particles
    << "\" NodesPerElement=\"1\">\n"
    << "        <DataItem Dimensions=\"" << l.particles
    << "\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">" << escape(l.h5_name)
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

std::filesystem::path sidecar(const std::filesystem::path& h5_file) {
  std::filesystem::path p = h5_file;
  p += ".xmf";
  return p;
}

}  // namespace

std::string xdmf_text(const XdmfLayout& l) {
  std::ostringstream o;
  o << kHeader;
  for (std::size_t k = 0; k < l.times.size(); ++k) grid(o, l, k);
  o << kTrailer;
  return o.str();
}

void write_xdmf(const std::filesystem::path& h5_file, const XdmfLayout& layout) {
  const std::filesystem::path target = sidecar(h5_file);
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

void append_xdmf_frame(const std::filesystem::path& h5_file, const XdmfLayout& layout) {
  // Overwrites the closing tags with the new Grid and the tags again: O(1) per frame, where
  // rewriting the whole sidecar would make a long run quadratic.
  const std::filesystem::path target = sidecar(h5_file);
  std::fstream io(target, std::ios::in | std::ios::out | std::ios::binary);
  std::error_code ec;
  const auto size = std::filesystem::file_size(target, ec);
  std::string tail(kTrailer.size(), '\0');
  if (!ec && io && size >= tail.size()) {
    io.seekg(static_cast<std::streamoff>(size - tail.size()));
    io.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  }
  if (layout.times.size() < 2 || !io || tail != kTrailer) {
    io.close();
    write_xdmf(h5_file, layout);  // first frame, or a sidecar not written by us: start over
    return;
  }
  std::ostringstream o;
  grid(o, layout, layout.times.size() - 1);
  o << kTrailer;
  io.seekp(static_cast<std::streamoff>(size - tail.size()));
  io << o.str();
  io.flush();
  if (!io) throw WriteError(target, "cannot append to the XDMF sidecar");
}

}  // namespace grancyl::io::detail
