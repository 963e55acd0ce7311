// H5MD frames to pictures: one frame, selections, numbered sequences.
#include "grancyl/render/series.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <unordered_map>

#include "grancyl/plot/png_file.hpp"

namespace grancyl::render {

ParticleView view_of(const io::SnapshotFrame& f) {
  ParticleView v;
  v.x = f.x;
  v.y = f.y;
  v.z = f.z;
  v.diameter = f.diameter;
  v.species = f.species;
  v.id = f.id;
  return v;
}

ParticleView view_of(const Particles& p) {
  ParticleView v;
  v.x = p.x;
  v.y = p.y;
  v.z = p.z;
  v.diameter = p.diameter;
  v.species = p.species;
  v.id = p.id;
  return v;
}

namespace {
std::vector<double> magnitudes(const std::vector<double>& a, const std::vector<double>& b,
                               const std::vector<double>& c) {
  std::vector<double> m(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    m[i] = std::sqrt(a[i] * a[i] + b[i] * b[i] + c[i] * c[i]);
  return m;
}
}  // namespace

std::vector<double> speed_of(const Particles& p) {
  return magnitudes(p.vx, p.vy, p.vz);
}
std::vector<double> spin_of(const Particles& p) {
  return magnitudes(p.wx, p.wy, p.wz);
}

DrumGeometry drum_of(const io::SnapshotInfo& info) {
  DrumGeometry d;
  if (info.drum_diameter > 0) d.diameter = info.drum_diameter;
  if (info.drum_length > 0) d.length = info.drum_length;
  return d;
}

std::optional<ScalarField> parse_scalar_field(std::string_view name) {
  if (name == "speed") return ScalarField::kSpeed;
  if (name == "vz") return ScalarField::kAxialVelocity;
  if (name == "z0") return ScalarField::kStartZ;
  return std::nullopt;
}

std::string_view scalar_field_label(ScalarField f) {
  switch (f) {
    case ScalarField::kSpeed:
      return "SPEED";
    case ScalarField::kAxialVelocity:
      return "VZ";
    case ScalarField::kStartZ:
      return "Z0";
    case ScalarField::kNone:
      break;
  }
  return "";
}

namespace {

// The top-level `name = "..."` of a scene file (before any [table]); empty if none.
std::string scene_name(const std::string& toml) {
  std::size_t pos = 0;
  while (pos < toml.size()) {
    std::size_t end = toml.find('\n', pos);
    if (end == std::string::npos) end = toml.size();
    std::string line = toml.substr(pos, end - pos);
    pos = end + 1;
    const std::size_t a = line.find_first_not_of(" \t");
    if (a == std::string::npos || line[a] == '#') continue;
    if (line[a] == '[') break;
    if (line.compare(a, 4, "name") != 0) continue;
    std::size_t b = line.find_first_not_of(" \t", a + 4);
    if (b == std::string::npos || line[b] != '=') continue;
    b = line.find_first_of("\"'", b);
    if (b == std::string::npos) continue;
    const std::size_t e = line.find(line[b], b + 1);
    if (e == std::string::npos) continue;
    return line.substr(b + 1, e - b - 1);
  }
  return {};
}

std::string fmt(const char* f, double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

std::string run_id_of(const io::H5mdReader& reader, const std::filesystem::path& file) {
  const std::string n = scene_name(reader.info().scene_toml);
  return n.empty() ? file.stem().string() : n;
}

std::vector<std::uint32_t> select_ids(const io::SnapshotFrame& frame, const DrumGeometry& drum,
                                      const Filters& filters) {
  const ParticleView v = view_of(frame);
  const std::vector<std::uint8_t> keep = filter_mask(v, drum, filters);
  std::vector<std::uint32_t> ids;
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) ids.push_back(frame.id.empty() ? static_cast<std::uint32_t>(i) : frame.id[i]);
  std::sort(ids.begin(), ids.end());
  return ids;
}

plot::Canvas render_frame(const io::H5mdReader& reader, std::size_t index, RenderOptions options,
                          const FrameStyle& style, RenderInfo* info) {
  const io::SnapshotInfo& fi = reader.info();
  if (index >= fi.frames)
    throw std::invalid_argument("frame " + std::to_string(index) + " not in the file (" +
                                std::to_string(fi.frames) + " frames)");
  const io::SnapshotFrame f = reader.frame(index);
  const DrumGeometry drum = drum_of(fi);
  ParticleView v = view_of(f);

  std::vector<double> scalar;
  if (style.scalar != ScalarField::kNone) {
    const std::size_t n = f.x.size();
    scalar.assign(n, 0.0);
    switch (style.scalar) {
      case ScalarField::kSpeed:
      case ScalarField::kAxialVelocity:
        if (f.vx.size() != n)
          throw std::invalid_argument("the file has no velocities to colour by");
        for (std::size_t i = 0; i < n; ++i)
          scalar[i] = style.scalar == ScalarField::kSpeed
                          ? std::sqrt(f.vx[i] * f.vx[i] + f.vy[i] * f.vy[i] + f.vz[i] * f.vz[i])
                          : f.vz[i];
        break;
      case ScalarField::kStartZ: {
        const io::SnapshotFrame ref = reader.frame(std::min(style.reference_frame, fi.frames - 1));
        std::unordered_map<std::uint32_t, double> z0;
        z0.reserve(ref.z.size());
        for (std::size_t i = 0; i < ref.z.size(); ++i)
          z0[ref.id.empty() ? static_cast<std::uint32_t>(i) : ref.id[i]] = ref.z[i];
        for (std::size_t i = 0; i < n; ++i) {
          const auto it = z0.find(f.id.empty() ? static_cast<std::uint32_t>(i) : f.id[i]);
          scalar[i] = it == z0.end() ? NAN : it->second;
        }
        if (!options.scalar_min) options.scalar_min = 0.0;
        if (!options.scalar_max) options.scalar_max = drum.length;
        break;
      }
      case ScalarField::kNone:
        break;
    }
    v.scalar = scalar;
    options.colour = ColourMode::kScalar;
    if (options.scalar_label.empty()) options.scalar_label = scalar_field_label(style.scalar);
  }

  std::vector<std::string> lines;
  if (!style.run_id.empty()) lines.push_back("RUN " + style.run_id);
  if (style.show_time) {
    std::string t;
    if (std::isfinite(f.revolutions)) t += "REV " + fmt("%.1f", f.revolutions) + "  ";
    t += "STEP " + std::to_string(f.step) + "  T " + fmt("%.1f", f.time);
    lines.push_back(t);
  }
  lines.insert(lines.end(), options.legend_lines.begin(), options.legend_lines.end());
  options.legend_lines = std::move(lines);
  return render(v, drum, options, info);
}

int render_file_series(const std::filesystem::path& h5md, const std::filesystem::path& out_dir,
                       std::size_t every_k, const RenderOptions& options,
                       const SeriesOptions& series) {
  if (every_k == 0) throw std::invalid_argument("every_k must be at least 1");
  const io::H5mdReader reader(h5md);
  const std::size_t frames = reader.info().frames;
  if (frames == 0) throw std::invalid_argument(h5md.string() + ": no frames");
  const std::size_t last = std::min(series.last.value_or(frames - 1), frames - 1);
  if (series.first > last)
    throw std::invalid_argument("first frame " + std::to_string(series.first) +
                                " is past the last (" + std::to_string(last) + ")");
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error(out_dir.string() + ": cannot create (" + ec.message() + ")");
  int written = 0;
  for (std::size_t k = series.first; k <= last; k += every_k) {
    const plot::Canvas img = render_frame(reader, k, options, series.style);
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", written);
    const std::filesystem::path file = out_dir / (series.prefix + name);
    plot::write_png(file, img);
    if (series.on_written) series.on_written(static_cast<std::size_t>(written), k, file);
    ++written;
  }
  return written;
}

}  // namespace grancyl::render
