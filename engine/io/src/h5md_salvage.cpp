// salvage_snapshots(): the frames of a damaged snapshot file that still read, copied into a new
// file through the public writer (the layout is then the writer's own, docs/h5md.md).
#include <hdf5.h>

#include <algorithm>
#include <limits>
#include <optional>
#include <system_error>

#include "durable_write.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/io/salvage.hpp"
#include "h5_file.hpp"
#include "h5md_layout.hpp"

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
  Appendable position, velocity, species, diameter, revolutions;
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
    if (file.has("/observables/revolutions/value"))
      revolutions = Appendable::open(file, "/observables/revolutions/value", {});
    options.deflate = deflate_level(position);
    options.xdmf = false;  // the resume that follows writes the views and the sidecar
    options.selection = Selection::id_list(ids);
    steps = step.read_all<std::int64_t>();
    times = time.read_all<double>();
    // A writer killed part-way through a frame leaves the elements of different lengths.
    frames = std::min({steps.size(), times.size(), static_cast<std::size_t>(position.rows()),
                       static_cast<std::size_t>(species.rows()),
                       static_cast<std::size_t>(diameter.rows())});
    if (options.velocities) frames = std::min(frames, static_cast<std::size_t>(velocity.rows()));
  }

  Frame frame(std::size_t k) const {
    Frame f;
    f.step = steps[k];
    f.time = times[k];
    f.revolutions = revolutions.id() >= 0 && k < revolutions.rows()
                        ? revolutions.read_rows<double>(k, 1).at(0)
                        : std::numeric_limits<double>::quiet_NaN();
    f.id = ids;
    const std::size_t n = ids.size();
    const auto split = [n](const std::vector<float>& xyz, std::vector<float>& x,
                           std::vector<float>& y, std::vector<float>& z) {
      x.resize(n);
      y.resize(n);
      z.resize(n);
      for (std::size_t r = 0; r < n; ++r) {
        x[r] = xyz[3 * r];
        y[r] = xyz[3 * r + 1];
        z[r] = xyz[3 * r + 2];
      }
    };
    split(position.read_rows<float>(k, 1), f.x, f.y, f.z);
    if (options.velocities) split(velocity.read_rows<float>(k, 1), f.vx, f.vy, f.vz);
    f.species = species.read_rows<std::uint8_t>(k, 1);
    f.diameter = diameter.read_rows<float>(k, 1);
    return f;
  }
};

}  // namespace

SalvageReport salvage_snapshots(const std::filesystem::path& path) {
  detail::QuietErrors quiet;
  SalvageReport report;
  std::optional<DamagedSnapshots> old;
  try {
    old.emplace(H5File::open(path, detail::Open::kRead));
    report.found = old->frames;
  } catch (const FileUnavailable&) {
    throw;  // held open elsewhere, or its permissions: not damaged, not ours to move
  } catch (const FileFormatError& e) {
    report.stopped = e.what();
  }
  std::filesystem::path tmp = path;
  tmp += ".salvage";
  std::error_code ec;
  if (old && old->frames > 0) {
    try {
      H5mdWriter copy(tmp, old->geometry, old->options, old->scene_toml);
      for (std::size_t k = 0; k < old->frames; ++k) {
        Frame f;
        try {
          f = old->frame(k);
          if (k > 0 && f.step <= old->steps[k - 1])
            throw FileFormatError(path, h5md_element("position/step"), "steps do not increase");
        } catch (const FileFormatError& e) {
          report.stopped = "frame " + std::to_string(k) + ": " + e.what();
          break;
        }
        copy.write(f);
        ++report.kept;
      }
      copy.close();
      if (report.kept > 0) {
        // The selection as the damaged file described it, not as the ids it resolved to.
        H5File fixed = H5File::open(tmp, detail::Open::kReadWrite);
        fixed.write_string_attribute("/parameters", "selection", {old->selection}, true);
        fixed.close();
      }
    } catch (...) {
      std::filesystem::remove(tmp, ec);
      throw;
    }
  }
  old.reset();  // closes the damaged file before it is moved
  report.aside = damaged_name(path);
  std::filesystem::rename(path, report.aside, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw WriteError(path, "cannot move the damaged file to " + report.aside.string());
  }
  std::filesystem::remove(std::filesystem::path(path.string() + ".xmf"), ec);
  if (report.kept > 0) {
    detail::durable_rename(tmp, path);
  } else {
    std::filesystem::remove(tmp, ec);
  }
  return report;
}

}  // namespace grancyl::io
