#include <cmath>
#include <limits>
#include <optional>

#include "grancyl/io/h5md.hpp"
#include "h5_file.hpp"
#include "h5md_layout.hpp"

namespace grancyl::io {

namespace {

using detail::Appendable;
using detail::H5File;
using detail::Shape;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A per-particle H5MD element: time-dependent (a group with `value`, one row per frame) or
// time-independent (a plain dataset, the same for every frame).
struct ParticleElement {
  std::optional<Appendable> series;
  Shape fixed_shape;
  std::string fixed_name;

  bool present() const { return series.has_value() || !fixed_name.empty(); }

  template <class T>
  std::vector<T> row(const H5File& f, std::size_t frame) const {
    if (series) return series->read_rows<T>(frame, 1);
    if (!fixed_name.empty()) return f.read<T>(fixed_name);
    return {};
  }
};

ParticleElement find_element(const H5File& f, const std::string& g, const std::string& name,
                             const Shape& row, std::size_t frames) {
  ParticleElement e;
  const std::string path = g + "/" + name;
  if (f.has(path + "/value")) {
    e.series = Appendable::open(f, path + "/value", row);
    if (e.series->rows() < frames) {
      f.fail_format(path + "/value", std::to_string(e.series->rows()) + " frames, position has " +
                                         std::to_string(frames));
    }
  } else if (f.has(path)) {
    e.fixed_shape = f.shape(path);
    if (e.fixed_shape != row) {
      f.fail_format(path, "shape " + detail::shape_text(e.fixed_shape) + ", expected " +
                              detail::shape_text(row));
    }
    e.fixed_name = path;
  }
  return e;
}

// H5MD step/time: an array with one entry per frame, or (H5MD 1.1) a scalar interval with an
// optional `offset` attribute for regularly sampled data.
template <class T>
std::vector<T> sampling(const H5File& f, const std::string& name, std::size_t frames) {
  Shape s;
  std::vector<T> v = f.read<T>(name, &s);
  if (s.empty()) {
    T offset = 0;
    if (f.has_attribute(name, "offset")) {
      const auto o = f.read_attribute<T>(name, "offset");
      if (o.size() != 1) f.fail_format(name + "@offset", "expected one value");
      offset = o[0];
    }
    std::vector<T> out(frames);
    for (std::size_t i = 0; i < frames; ++i) out[i] = offset + static_cast<T>(i) * v.at(0);
    return out;
  }
  if (s.size() != 1 || s[0] < frames) {
    f.fail_format(name,
                  "shape " + detail::shape_text(s) + ", expected [" + std::to_string(frames) + "]");
  }
  v.resize(frames);
  return v;
}

}  // namespace

struct H5mdReader::Impl {
  H5File file;
  SnapshotInfo info;
  std::string g;
  Appendable position;
  ParticleElement velocity, species, diameter, id;
  std::vector<std::int64_t> steps;
  std::vector<double> times, revolutions;

  explicit Impl(const std::filesystem::path& path) : file(H5File::open(path, detail::Open::kRead)) {
    const H5File& f = file;
    if (!f.has("/h5md")) f.fail_format("/h5md", "missing group (not an H5MD file)");
    if (!f.has("/particles")) f.fail_format("/particles", "missing group (no particle data)");
    const auto groups = f.children("/particles");
    if (groups.empty()) f.fail_format("/particles", "no particle group");
    info.group = groups.front();
    for (const auto& name : groups) {
      if (name == "all") info.group = name;
    }
    g = "/particles/" + info.group;

    position = Appendable::open(f, g + "/position/value", {}, false);
    const Shape row = position.row_shape();
    if (row.size() != 2 || row[1] != 3) {
      f.fail_format(g + "/position/value",
                    "row shape " + detail::shape_text(row) + ", expected [n, 3]");
    }
    info.frames = position.rows();
    info.particles = row[0];
    const hsize_t n = row[0];
    steps = sampling<std::int64_t>(f, g + "/position/step", info.frames);
    times = f.has(g + "/position/time") ? sampling<double>(f, g + "/position/time", info.frames)
                                        : std::vector<double>(info.frames, kNaN);
    velocity = find_element(f, g, "velocity", {n, 3}, info.frames);
    species = find_element(f, g, "species", {n}, info.frames);
    diameter = find_element(f, g, "diameter", {n}, info.frames);
    id = find_element(f, g, "id", {n}, info.frames);
    revolutions.assign(info.frames, kNaN);
    if (f.has("/observables/revolutions/value")) {
      const auto r = Appendable::open(f, "/observables/revolutions/value", {});
      if (r.rows() >= info.frames) revolutions = r.read_rows<double>(0, info.frames);
    }
    read_geometry();
    if (f.has("/h5md/creator") && f.has_attribute("/h5md/creator", "name")) {
      info.creator = f.read_string_attribute1("/h5md/creator", "name");
      if (f.has_attribute("/h5md/creator", "version")) {
        info.creator += " " + f.read_string_attribute1("/h5md/creator", "version");
      }
    }
    if (f.has("/h5md/author") && f.has_attribute("/h5md/author", "name"))
      info.author = f.read_string_attribute1("/h5md/author", "name");
  }

  void read_geometry() {
    const H5File& f = file;
    const std::string box = g + "/box";
    if (!f.has(box)) f.fail_format(box, "missing group (H5MD requires a box)");
    if (f.has_attribute(box, "boundary")) {
      const auto b = f.read_string_attribute(box, "boundary");
      info.periodic = b.size() == 3 && b[2] == "periodic";
    }
    // Box edges: a vector or a matrix (diagonal taken), fixed or one per frame (first taken).
    std::string edges;
    if (f.has(box + "/edges/value"))
      edges = box + "/edges/value";
    else if (f.has(box + "/edges"))
      edges = box + "/edges";
    if (!edges.empty()) {
      Shape s;
      const auto e = f.read<double>(edges, &s);
      const bool timed = edges.ends_with("/value");
      const Shape one(s.begin() + (timed && !s.empty() ? 1 : 0), s.end());
      if (one == Shape{3}) {
        info.drum_diameter = e.at(0);
        info.drum_length = e.at(2);
      } else if (one == Shape{3, 3}) {
        info.drum_diameter = e.at(0);
        info.drum_length = e.at(8);
      }
    }
    if (f.has("/parameters")) {
      auto scalar = [&](const char* name) -> std::optional<double> {
        if (!f.has_attribute("/parameters", name)) return std::nullopt;
        const auto v = f.read_attribute<double>("/parameters", name);
        return v.empty() ? std::nullopt : std::optional<double>(v[0]);
      };
      if (auto d = scalar("drum_diameter")) info.drum_diameter = *d;
      if (auto l = scalar("drum_length")) info.drum_length = *l;
      info.b = scalar("size_ratio");
      if (f.has_attribute("/parameters", "selection")) {
        info.selection = f.read_string_attribute1("/parameters", "selection");
      }
      if (f.has("/parameters/scene_toml"))
        info.scene_toml = f.read_string("/parameters/scene_toml");
    }
    if (info.selection.empty()) info.selection = "all";
  }

  SnapshotFrame frame(std::size_t k) const {
    if (k >= info.frames) {
      file.fail_format(g + "/position/value",
                       "frame " + std::to_string(k) + " beyond " + std::to_string(info.frames));
    }
    SnapshotFrame fr;
    fr.step = steps[k];
    fr.time = times[k];
    fr.revolutions = revolutions[k];
    const std::size_t n = info.particles;
    detail::split_xyz(position.read_rows<double>(k, 1), n, fr.x, fr.y, fr.z);
    if (velocity.present())
      detail::split_xyz(velocity.row<double>(file, k), n, fr.vx, fr.vy, fr.vz);
    fr.species = species.row<std::uint8_t>(file, k);
    fr.diameter = diameter.row<double>(file, k);
    fr.id = id.row<std::uint32_t>(file, k);
    return fr;
  }
};

H5mdReader::H5mdReader(const std::filesystem::path& file) {
  detail::QuietErrors quiet;
  impl_ = std::make_unique<Impl>(file);
}

H5mdReader::~H5mdReader() = default;
H5mdReader::H5mdReader(H5mdReader&&) noexcept = default;
H5mdReader& H5mdReader::operator=(H5mdReader&&) noexcept = default;

const SnapshotInfo& H5mdReader::info() const {
  return impl_->info;
}

SnapshotFrame H5mdReader::frame(std::size_t index) const {
  detail::QuietErrors quiet;
  return impl_->frame(index);
}

SnapshotFile read_h5md(const std::filesystem::path& file) {
  H5mdReader reader(file);
  SnapshotFile out;
  out.info = reader.info();
  out.frames.reserve(out.info.frames);
  for (std::size_t k = 0; k < out.info.frames; ++k) out.frames.push_back(reader.frame(k));
  return out;
}

}  // namespace grancyl::io
