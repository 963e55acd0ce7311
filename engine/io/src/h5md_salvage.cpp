// salvage_snapshots(): the frames of a damaged snapshot file that still read, copied into a new
// file through the public writer (the layout is then the writer's own, docs/h5md.md).
#include <hdf5.h>

#include <algorithm>
#include <limits>
#include <optional>
#include <system_error>
#include <vector>

#include "grancyl/io/h5md.hpp"
#include "grancyl/io/salvage.hpp"
#include "h5_file.hpp"
#include "h5md_layout.hpp"
#include "salvage_file.hpp"

namespace grancyl::io {

namespace {

using detail::Appendable;
using detail::H5File;
using detail::h5md_element;

// gzip level of a dataset's filter pipeline (0: none).
int deflate_level(const Appendable& a) {
  detail::Hid plist(H5Dget_create_plist(a.id()));
  if (!plist.valid()) return 0;
  unsigned flags = 0;
  std::size_t n = 1;
  unsigned level = 0;
  if (H5Pget_filter_by_id2(plist.get(), H5Z_FILTER_DEFLATE, &flags, &n, &level, 0, nullptr,
                           nullptr) < 0)
    return 0;
  return static_cast<int>(level);
}

// The damaged file, opened read-only, with what a copy needs; every read can throw
// FileFormatError.
struct DamagedSnapshots {
  H5File file;
  SnapshotGeometry geometry;
  H5mdOptions options;
  std::string selection, scene_toml;
  std::vector<std::uint32_t> ids;
  std::vector<std::int64_t> steps;
  std::vector<double> times;
  std::string build_id, creator_version;
  Appendable position, velocity, species, diameter, id, edges, revolutions;
  std::size_t frames = 0;  // rows every element holds

  explicit DamagedSnapshots(H5File f) : file(std::move(f)) {
    const auto attribute = [&](const char* name) {
      const auto v = file.read_attribute<double>("/parameters", name);
      if (v.size() != 1) file.fail_format("/parameters", std::string(name) + " is not a scalar");
      return v[0];
    };
    geometry.drum_diameter = attribute("drum_diameter");
    geometry.drum_length = attribute("drum_length");
    geometry.size_ratio = attribute("size_ratio");
    const auto periodic = file.read_attribute<int>("/parameters", "periodic");
    geometry.periodic = periodic.size() == 1 && periodic[0] != 0;
    selection = file.read_string_attribute1("/parameters", "selection");
    if (file.has("/parameters/scene_toml")) scene_toml = file.read_string("/parameters/scene_toml");
    if (file.has_attribute("/h5md/author", "name"))
      options.author = file.read_string_attribute1("/h5md/author", "name");
    ids = file.read_1d<std::uint32_t>("/parameters/selected_ids", -1);
    const hsize_t n = ids.size();
    Appendable step = Appendable::open(file, h5md_element("position/step"), {});
    Appendable time = Appendable::open(file, h5md_element("position/time"), {});
    position = Appendable::open(file, h5md_element("position/value"), {n, 3});
    options.velocities = file.has(h5md_element("velocity/value"));
    if (options.velocities)
      velocity = Appendable::open(file, h5md_element("velocity/value"), {n, 3});
    species = Appendable::open(file, h5md_element("species/value"), {n});
    diameter = Appendable::open(file, h5md_element("diameter/value"), {n});
    id = Appendable::open(file, h5md_element("id/value"), {n});
    // The box edges are the drum's (the copy writes its own): counted as the writer's reopen
    // counts them when they read, and not needed when they do not.
    try {
      edges = Appendable::open(file, h5md_element("box/edges/value"), {3, 3});
    } catch (const FileFormatError&) {
      edges = Appendable();
    }
    if (file.has("/observables/revolutions/value"))
      revolutions = Appendable::open(file, "/observables/revolutions/value", {});
    options.deflate = deflate_level(position);
    options.xdmf = false;  // the resume that follows writes the views and the sidecar
    options.selection = Selection::id_list(ids);
    steps = step.read_all<std::int64_t>();
    times = time.read_all<double>();
    // A writer killed part-way through a frame leaves the elements of different lengths: the
    // frames every element holds, as the writer's own reopen counts them.
    frames = std::min(steps.size(), times.size());
    for (const Appendable* a :
         {&position, &velocity, &species, &diameter, &id, &edges, &revolutions})
      if (a->id() >= 0) frames = std::min(frames, static_cast<std::size_t>(a->rows()));
    if (file.has_attribute("/parameters", "build_id"))
      build_id = file.read_string_attribute1("/parameters", "build_id");
    if (file.has_attribute("/h5md/creator", "version"))
      creator_version = file.read_string_attribute1("/h5md/creator", "version");
  }

  Frame frame(std::size_t k) const {
    // A row the extent counts whose chunk was never indexed reads as zeros, without an error.
    for (const Appendable* a : {&position, &velocity, &species, &diameter})
      if (a->id() >= 0 && !a->row_stored(k))
        throw FileFormatError(file.path(), h5md_element("position/value"),
                              "frame " + std::to_string(k) + " is not all on disk");
    Frame f;
    f.step = steps[k];
    f.time = times[k];
    f.revolutions = revolutions.id() >= 0 ? revolutions.read_rows<double>(k, 1).at(0)
                                          : std::numeric_limits<double>::quiet_NaN();
    f.id = ids;
    const std::size_t n = ids.size();
    detail::split_xyz(position.read_rows<float>(k, 1), n, f.x, f.y, f.z);
    if (options.velocities) detail::split_xyz(velocity.read_rows<float>(k, 1), n, f.vx, f.vy, f.vz);
    f.species = species.read_rows<std::uint8_t>(k, 1);
    f.diameter = diameter.read_rows<float>(k, 1);
    return f;
  }

  // What the public writer wrote as its own: the selection as the damaged file described it
  // (not the ids it resolved to), and the build and version that wrote the frames.
  void restore_provenance(const std::filesystem::path& copy) const {
    H5File fixed = H5File::open(copy, detail::Open::kReadWrite);
    fixed.write_string_attribute("/parameters", "selection", {selection}, true);
    if (!build_id.empty())
      fixed.write_string_attribute("/parameters", "build_id", {build_id}, true);
    if (!creator_version.empty())
      fixed.write_string_attribute("/h5md/creator", "version", {creator_version}, true);
    fixed.close();
  }
};

}  // namespace

SalvageReport salvage_snapshots(const std::filesystem::path& path) {
  detail::QuietErrors quiet;
  const auto open = [&] { return DamagedSnapshots(H5File::open(path, detail::Open::kRead)); };
  const auto copy = [&](const DamagedSnapshots& old, const std::filesystem::path& tmp,
                        SalvageReport& report) {
    report.found = old.frames;
    if (old.frames == 0) return;
    H5mdWriter out(tmp, old.geometry, old.options, old.scene_toml);
    for (std::size_t k = 0; k < old.frames; ++k) {
      Frame f;
      try {
        f = old.frame(k);
        if (k > 0 && f.step <= old.steps[k - 1])
          throw FileFormatError(path, h5md_element("position/step"), "steps do not increase");
      } catch (const FileFormatError& e) {
        report.stopped = "frame " + std::to_string(k) + ": " + e.what();
        break;
      }
      out.write(f);
      ++report.kept;
    }
    out.close();
    if (report.kept > 0) old.restore_provenance(tmp);
  };
  SalvageReport report = detail::salvage_file<DamagedSnapshots>(path, open, copy);
  std::error_code ec;
  std::filesystem::remove(std::filesystem::path(path.string() + ".xmf"), ec);
  return report;
}

}  // namespace grancyl::io
