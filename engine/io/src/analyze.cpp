#include "grancyl/io/analyze.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <ostream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/observables.hpp"
#include "grancyl/scene.hpp"
#include "grancyl/scene_file.hpp"
#include "h5_file.hpp"

namespace grancyl::io {

namespace {

std::string g_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

BinError::BinError(bool axial_, double value_, const std::string& reason_)
    : std::invalid_argument(std::string(axial_ ? "axial" : "radial") + " bin " + g_text(value_) +
                            ": " + reason_),
      axial(axial_),
      value(value_),
      reason(reason_) {}

namespace {

struct Config {
  std::vector<double> x, y, z, diameter;
  std::vector<std::uint8_t> species;
};

AnalysisRow analyze(const Config& c, const AnalysisResult& r, const AnalysisOptions& o) {
  ConfigView v;
  v.x = c.x;
  v.y = c.y;
  v.z = c.z;
  v.diameter = c.diameter;
  v.species = c.species;
  v.drum_diameter = r.drum_diameter;
  v.drum_length = r.drum_length;
  v.b = r.b;
  AnalysisRow row;
  row.s_a = axial_segregation(v, r.slice_width);
  row.s_r = radial_segregation(v);
  row.axial_profile = axial_profile(v, r.slice_width);
  row.radial_profile = radial_profile(v, r.depth_bin);
  row.bands = count_bands(row.axial_profile, o.min_band_slices, kBandThreshold,
                          r.periodic ? AxialEnds::periodic : AxialEnds::capped);
  return row;
}

// The scene check's ranges (docs/scene-file.md): axial [L / 100000, L], radial
// [D / 100000, D / 2], so at most 100000 slices or depth bins. A bin given is held to all of
// it; one from the file's scene or the defaults only to the bin count (the scene check held
// the scene's, and a default wider than a short drum is no one's mistake).
void check_bin(bool axial, double bin, double extent, bool given, const std::string& from) {
  std::string reason;
  const std::string extent_text = std::string(axial ? "L" : "D") + " = " + g_text(extent);
  const double lo = extent / 100'000, hi = axial ? extent : extent / 2;
  const std::string range = "; allowed range [" + g_text(lo) + ", " + g_text(hi) + "]";
  if (!(std::isfinite(bin) && bin > 0)) {
    reason = "must be a length > 0";
  } else if (extent > 0 && bin < lo) {
    reason = std::string("gives more than 100000 ") + (axial ? "slices" : "bins") + " across " +
             extent_text + range;
  } else if (extent > 0 && given && bin > hi) {
    reason = (axial ? "wider than the drum (" : "more than half the drum's diameter (") +
             extent_text + ")" + range;
  }
  if (reason.empty()) return;
  if (given) throw BinError(axial, bin, reason);
  throw std::invalid_argument(std::string(axial ? "axial" : "radial") + " bin " + g_text(bin) +
                              " (" + from + ") " + reason);
}

// The bins: the options', else those of the scene the file stores, else the defaults.
void choose_bins(AnalysisResult& r, const std::string& scene_toml, const AnalysisOptions& o) {
  r.bins_from = "default";
  if (!scene_toml.empty()) {
    try {
      const Scene s = parse_scene(scene_toml, "the file's stored scene");
      r.slice_width = s.output.axial_bin;
      r.depth_bin = s.output.radial_bin;
      r.bins_from = "the file's scene";
    } catch (const SceneError& e) {
      r.warnings.push_back(std::string("the stored scene does not parse (") + e.what() +
                           "): default bins used");
    }
  }
  if (o.slice_width || o.depth_bin) r.bins_from = "option";
  if (o.slice_width) r.slice_width = *o.slice_width;
  if (o.depth_bin) r.depth_bin = *o.depth_bin;
  check_bin(true, r.slice_width, r.drum_length, o.slice_width.has_value(), r.bins_from);
  check_bin(false, r.depth_bin, r.drum_diameter, o.depth_bin.has_value(), r.bins_from);
}

// A frame with a non-finite coordinate or diameter has no defined slice or depth.
void check_finite(const SnapshotFrame& f, const std::filesystem::path& file,
                  const std::string& group, std::size_t k) {
  const auto bad = [](const std::vector<double>& v) {
    return std::find_if(v.begin(), v.end(), [](double a) { return !std::isfinite(a); }) - v.begin();
  };
  for (const auto& [v, what] : {std::pair{&f.x, "position"}, std::pair{&f.y, "position"},
                                std::pair{&f.z, "position"}, std::pair{&f.diameter, "diameter"}}) {
    const auto i = static_cast<std::size_t>(bad(*v));
    if (i < v->size())
      throw FileFormatError(file, "/particles/" + group + "/" + what,
                            "frame " + std::to_string(k) + ", particle " + std::to_string(i) +
                                ": not a finite number");
  }
}

const std::string* find_field(const std::vector<SceneField>& fields, const std::string& key) {
  for (const auto& f : fields) {
    if (f.key == key) return &f.value;
  }
  return nullptr;
}

double field_number(const std::vector<SceneField>& fields, const std::string& key,
                    const std::filesystem::path& file) {
  if (const std::string* v = find_field(fields, key)) return std::stod(*v);
  throw FileFormatError(file, "/scene/physics", "no " + key);
}

AnalysisResult analyze_checkpoint(const std::filesystem::path& file, const AnalysisOptions& o) {
  const CheckpointInfo info = read_checkpoint_info(file);
  const SimulationState s = read_checkpoint_unchecked(file);
  AnalysisResult r;
  r.file = file;
  r.kind = "checkpoint";
  r.selection = "all";
  r.particles = s.particles.size();
  r.drum_diameter = field_number(info.physics, "drum.diameter", file);
  r.drum_length = field_number(info.physics, "drum.length", file);
  r.b = field_number(info.physics, "fill.b", file);
  const std::string* periodic = find_field(info.physics, "drum.periodic");
  r.periodic = periodic && *periodic == "true";
  choose_bins(r, info.scene_toml, o);
  const Particles& p = s.particles;
  AnalysisRow row = analyze({p.x, p.y, p.z, p.diameter, p.species}, r, o);
  row.step = s.step;
  row.time = s.time;
  row.revolutions = s.phase / (2 * std::numbers::pi);
  r.rows.push_back(std::move(row));
  return r;
}

AnalysisResult analyze_h5md(const std::filesystem::path& file, const AnalysisOptions& o) {
  const H5mdReader reader(file);
  const SnapshotInfo& info = reader.info();
  AnalysisResult r;
  r.file = file;
  r.kind = "h5md";
  r.selection = info.selection;
  r.particles = info.particles;
  r.drum_diameter = info.drum_diameter;
  r.drum_length = info.drum_length;
  r.periodic = info.periodic;
  choose_bins(r, info.scene_toml, o);
  if (info.selection != "all") {
    r.warnings.push_back("the file holds a subset (" + info.selection +
                         "): the measures describe that subset only");
  }
  for (std::size_t k = 0; k < info.frames; ++k) {
    SnapshotFrame f = reader.frame(k);
    if (f.species.empty()) {
      if (k == 0)
        r.warnings.push_back(
            "no species in the file: all particles taken as small, so S_a and S_r read 0");
      f.species.assign(f.x.size(), kSmall);
    }
    if (k == 0) {
      if (info.b) {
        r.b = *info.b;
      } else {
        // Both size distributions have the same shape, scaled by b: the ratio of mean diameters.
        double sum[2] = {0, 0};
        std::size_t count[2] = {0, 0};
        for (std::size_t i = 0; i < f.diameter.size(); ++i) {
          sum[f.species[i] ? 1 : 0] += f.diameter[i];
          ++count[f.species[i] ? 1 : 0];
        }
        r.b = count[0] && count[1] ? (sum[1] / count[1]) / (sum[0] / count[0]) : 1.8;
        r.warnings.push_back("no size ratio in /parameters: b = " + std::to_string(r.b) +
                             (count[0] && count[1] ? " from mean diameters" : " assumed"));
      }
      if (r.drum_diameter <= 0 || r.drum_length <= 0) {
        throw FileFormatError(file, "/particles/" + info.group + "/box",
                              "no drum size (box edges or /parameters@drum_diameter, drum_length)");
      }
    }
    if (f.diameter.empty()) {
      if (k == 0) r.warnings.push_back("no diameters in the file: nominal sizes used");
      f.diameter.resize(f.x.size());
      for (std::size_t i = 0; i < f.x.size(); ++i) {
        f.diameter[i] = f.species[i] ? r.b * kSmallDiameter : kSmallDiameter;
      }
    }
    check_finite(f, file, info.group, k);
    AnalysisRow row = analyze({f.x, f.y, f.z, f.diameter, f.species}, r, o);
    row.step = f.step;
    row.time = f.time;
    row.revolutions = f.revolutions;
    r.rows.push_back(std::move(row));
  }
  return r;
}

}  // namespace

AnalysisResult analyze_snapshot_file(const std::filesystem::path& file,
                                     const AnalysisOptions& options) {
  bool checkpoint = false;
  {
    detail::QuietErrors quiet;
    const auto f = detail::H5File::open(file, detail::Open::kRead);
    checkpoint = f.has_attribute("/", "format") &&
                 f.read_string_attribute1("/", "format") == "grancyl-checkpoint";
    if (!checkpoint && !f.has("/h5md")) {
      f.fail_format("/", "neither an H5MD snapshot file nor a grancyl checkpoint");
    }
  }
  return checkpoint ? analyze_checkpoint(file, options) : analyze_h5md(file, options);
}

void write_analysis_table(std::ostream& out, const AnalysisResult& r) {
  out << "# file\t" << r.file.string() << "\n# kind\t" << r.kind << "\n# particles\t" << r.particles
      << "\n# selection\t" << r.selection << "\n# drum\tD = " << r.drum_diameter
      << "\tL = " << r.drum_length << (r.periodic ? " (periodic)" : "") << "\tb = " << r.b
      << "\n# bins\taxial " << r.slice_width << "\tradial " << r.depth_bin << "\t(" << r.bins_from
      << ")\n";
  for (const auto& w : r.warnings) out << "# warning\t" << w << "\n";
  out << "step\ttime\trevolutions\ts_a\ts_r\tbands\n";
  for (const auto& row : r.rows) {
    out << row.step << '\t' << row.time << '\t' << row.revolutions << '\t' << row.s_a << '\t'
        << row.s_r << '\t' << row.bands << '\n';
  }
}

void write_profiles_table(std::ostream& out, const AnalysisResult& r, bool radial) {
  for (const auto& row : r.rows) {
    out << row.step;
    for (double v : radial ? row.radial_profile : row.axial_profile) out << '\t' << v;
    out << '\n';
  }
}

}  // namespace grancyl::io
