// TOML scene files <-> Scene, and the validation every scene passes before a run.
//
// Parsing is two-staged: scene_from_table() only checks shape (known keys, types, finite
// numbers) and fills a Scene on top of default_scene(); validate_scene() then checks ranges
// and cross-field rules on the Scene itself, so scenes built from protobuf get exactly the
// same checks. parse_scene() adds the source name and, where it can, the line number.
#include "grancyl/scene_file.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "grancyl/fill.hpp"
#include "grancyl/observables.hpp"
#include "neighbour_list.hpp"

namespace grancyl {

SceneError::SceneError(std::string key, const std::string& message)
    : std::runtime_error(message), key_(std::move(key)) {}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kMaxParticles = 50'000'000;
// Random close packing of spheres is about 0.64; beyond 0.62 of the effective volume a
// lattice fill cannot be placed without large overlaps.
constexpr double kMaxPackingFraction = 0.62;
constexpr int kMaxThreads = 4096;
constexpr int kMaxCheckpointsKept = 1000;
constexpr std::size_t kMaxAuthorBytes = 1024;
// Slices per axial profile and bins per radial one: every sample stores a row of each.
constexpr double kMaxProfileBins = 100'000;

using KeyList = std::span<const std::string_view>;

constexpr std::string_view kTopKeys[] = {"name",    "dt",        "gravity", "revolutions",
                                         "threads", "drum",      "fill",    "particles",
                                         "forces",  "neighbour", "output"};
constexpr std::string_view kDrumKeys[] = {"diameter", "length", "omega",
                                          "periodic", "wall",   "wall_grain_diameter"};
constexpr std::string_view kFillKeys[] = {
    "n", "rho", "b", "big_fraction", "initial", "blocks", "initial_speed", "seed", "from_file"};
constexpr std::string_view kParticleKeys[] = {"r", "v", "w", "diameter", "species"};
constexpr std::string_view kForceKeys[] = {"k_n",
                                           "gamma_n",
                                           "k_g",
                                           "k_g_wall",
                                           "u_reset",
                                           "gamma_s_ss",
                                           "gamma_s_sb",
                                           "gamma_s_bb",
                                           "mu_ss",
                                           "mu_sb",
                                           "mu_bb",
                                           "gamma_s_wall_small",
                                           "gamma_s_wall_big",
                                           "mu_wall_small",
                                           "mu_wall_big",
                                           "normal_damping",
                                           "sliding_friction",
                                           "tangential_spring",
                                           "wall_friction"};
constexpr std::string_view kNeighbourKeys[] = {"skin"};
constexpr std::string_view kOutputKeys[] = {
    "sample_interval",  "axial_bin",      "radial_bin", "checkpoint_interval",
    "checkpoints_kept", "snapshot_every", "author"};

// ---------------------------------------------------------------- formatting

// Shortest decimal text that reads back as the same double ("0.7", "1e-05", "inf").
std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, result.ptr);
}

// Derived quantities in messages: six significant digits are plenty to read.
std::string format_approx(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// As format_number, but always a TOML float ("30.0", not the integer "30").
std::string format_toml_float(double v) {
  std::string s = format_number(v);
  if (std::isfinite(v) && s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string format_vec3(const std::array<double, 3>& a) {
  return "[" + format_toml_float(a[0]) + ", " + format_toml_float(a[1]) + ", " +
         format_toml_float(a[2]) + "]";
}

// A TOML basic string: quotes, backslashes and control characters escaped.
std::string quote(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string join(KeyList keys) {
  std::string out;
  for (const auto k : keys) {
    if (!out.empty()) out += ", ";
    out += k;
  }
  return out;
}

// ---------------------------------------------------------------- errors

[[noreturn]] void reject(const std::string& key, std::string_view shown, std::string_view reason) {
  throw SceneError(key, key + " = " + std::string(shown) + ": " + std::string(reason));
}

// For rules about a key's presence rather than its value.
[[noreturn]] void reject_key(const std::string& key, std::string_view reason) {
  throw SceneError(key, key + ": " + std::string(reason));
}

// An interval with open or closed ends, printed the way the messages show ranges.
struct Interval {
  double lo, hi;
  bool lo_open, hi_open;

  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string str() const {
    return std::string(lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) +
           (hi_open ? ")" : "]");
  }
};
constexpr Interval kPositive{0, kInf, true, true};
constexpr Interval kNonNegative{0, kInf, false, true};
constexpr Interval kAnyFinite{-kInf, kInf, true, true};
constexpr Interval kFrictionRange{0, 10, false, false};

// `why` explains a bound derived from other settings, so the user knows what to change.
void check_real(const std::string& key, double v, Interval range, std::string_view why = {}) {
  if (!std::isfinite(v)) reject(key, format_number(v), "must be a finite number");
  if (!range.contains(v)) {
    std::string reason = "allowed range " + range.str();
    if (!why.empty()) reason += " (" + std::string(why) + ")";
    reject(key, format_number(v), reason);
  }
}

void check_int(const std::string& key, std::int64_t v, std::int64_t lo, std::int64_t hi,
               std::string_view why = {}) {
  if (v < lo || v > hi) {
    std::string reason = "allowed range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!why.empty()) reason += " (" + std::string(why) + ")";
    reject(key, std::to_string(v), reason);
  }
}

// ---------------------------------------------------------------- reading TOML

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// Typos such as "neighbor" or "omgea" are the usual cause of an unknown key.
std::string did_you_mean(std::string_view key, KeyList allowed) {
  std::string_view best;
  std::size_t best_distance = 3;  // suggest only close matches
  for (const auto k : allowed) {
    const std::size_t d = edit_distance(key, k);
    if (d < best_distance) best = k, best_distance = d;
  }
  return best.empty() ? std::string() : " (did you mean \"" + std::string(best) + "\"?)";
}

std::string_view type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    default:
      return "a date/time";
  }
}

// The value as the user wrote it, on one line, for messages.
std::string show(const toml::node& n) {
  if (const auto* str = n.as_string()) return quote(str->get());
  if (const auto* f = n.as_floating_point()) return format_toml_float(f->get());
  if (n.is_table()) return "{...}";
  if (const auto* arr = n.as_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < arr->size(); ++i) out += (i ? ", " : "") + show(*arr->get(i));
    return out + "]";
  }
  std::ostringstream os;  // integers, booleans, dates
  n.visit([&os](const auto& v) { os << v; });
  return os.str();
}

[[noreturn]] void wrong_type(const std::string& key, const toml::node& n, std::string_view want) {
  reject(key, show(n), "must be " + std::string(want) + ", not " + std::string(type_name(n)));
}

// TOML integers count as numbers too: "diameter = 30" means 30.0.
std::optional<double> as_number(const toml::node& n) {
  if (const auto* f = n.as_floating_point()) return f->get();
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  return std::nullopt;
}

double node_to_real(const std::string& key, const toml::node& n) {
  const std::optional<double> v = as_number(n);
  if (!v) wrong_type(key, n, "a number");
  if (!std::isfinite(*v)) reject(key, show(n), "must be a finite number");
  return *v;
}

std::array<double, 3> node_to_vec3(const std::string& key, const toml::node& n) {
  constexpr std::string_view kWant = "an array of 3 numbers [x, y, z]";
  const auto* arr = n.as_array();
  if (arr == nullptr || arr->size() != 3) wrong_type(key, n, kWant);
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    const std::optional<double> v = as_number(*arr->get(i));
    if (!v) wrong_type(key, n, kWant);
    if (!std::isfinite(*v)) reject(key, show(n), "components must be finite numbers");
    out[i] = *v;
  }
  return out;
}

// Type-checked reads from one TOML table. `path` is the table's dotted key prefix and
// `label` how messages place the table ("in [forces]", "at the top level").
class TableReader {
 public:
  TableReader(const toml::table& table, std::string path, std::string label)
      : table_(table), path_(std::move(path)), label_(std::move(label)) {}

  std::string key(std::string_view k) const {
    return path_.empty() ? std::string(k) : path_ + "." + std::string(k);
  }
  const toml::node* find(std::string_view k) const { return table_.get(k); }

  void allow_only(KeyList allowed) const {
    for (const auto& [k, node] : table_) {
      const std::string_view name = k.str();
      if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
      reject_key(key(name), "unknown key" + did_you_mean(name, allowed) + "; allowed keys " +
                                label_ + ": " + join(allowed));
    }
  }

  // The named sub-table, or an empty one when the key is absent.
  TableReader sub_table(std::string_view k) const {
    static const toml::table kEmpty;
    const toml::node* n = find(k);
    if (n == nullptr) return TableReader(kEmpty, key(k), "in [" + key(k) + "]");
    if (!n->is_table()) wrong_type(key(k), *n, "a table");
    return TableReader(*n->as_table(), key(k), "in [" + key(k) + "]");
  }

  // Each read leaves `out` unchanged when the key is absent (the default stays).
  void read(std::string_view k, double& out) const {
    if (const toml::node* n = find(k)) out = node_to_real(key(k), *n);
  }
  void read(std::string_view k, std::optional<double>& out) const {
    if (const toml::node* n = find(k)) out = node_to_real(key(k), *n);
  }
  void read(std::string_view k, std::int64_t& out) const {
    if (const toml::node* n = find(k)) out = integer(k, *n);
  }
  void read(std::string_view k, std::optional<std::int64_t>& out) const {
    if (const toml::node* n = find(k)) out = integer(k, *n);
  }
  void read(std::string_view k, int& out) const {
    const toml::node* n = find(k);
    if (n == nullptr) return;
    const std::int64_t v = integer(k, *n);
    check_int(key(k), v, INT_MIN, INT_MAX);
    out = static_cast<int>(v);
  }
  void read(std::string_view k, bool& out) const {
    const toml::node* n = find(k);
    if (n == nullptr) return;
    if (!n->is_boolean()) wrong_type(key(k), *n, "true or false");
    out = n->as_boolean()->get();
  }
  void read(std::string_view k, std::string& out) const {
    const toml::node* n = find(k);
    if (n == nullptr) return;
    if (!n->is_string()) wrong_type(key(k), *n, "a string");
    out = n->as_string()->get();
  }
  void read(std::string_view k, std::array<double, 3>& out) const {
    if (const toml::node* n = find(k)) out = node_to_vec3(key(k), *n);
  }

 private:
  std::int64_t integer(std::string_view k, const toml::node& n) const {
    if (!n.is_integer()) wrong_type(key(k), n, "an integer");
    return n.as_integer()->get();
  }

  const toml::table& table_;
  std::string path_;
  std::string label_;
};

// Seeds are unsigned 64-bit; TOML integers stop at 2^63 - 1, so larger seeds are written as
// decimal strings.
std::uint64_t read_seed(const std::string& key, const toml::node& n) {
  if (const auto* i = n.as_integer()) {
    if (i->get() < 0) reject(key, show(n), "allowed range [0, 18446744073709551615]");
    return static_cast<std::uint64_t>(i->get());
  }
  if (const auto* s = n.as_string()) {
    const std::string& text = s->get();
    std::uint64_t v = 0;
    const auto result = std::from_chars(text.data(), text.data() + text.size(), v);
    if (result.ec != std::errc() || result.ptr != text.data() + text.size() || text.empty())
      reject(key, show(n), "a string seed must be a decimal integer in [0, 18446744073709551615]");
    return v;
  }
  wrong_type(key, n, "a non-negative integer");
}

InitialState parse_initial(const std::string& key, const toml::node& n) {
  if (!n.is_string()) wrong_type(key, n, "a string");
  const std::string& s = n.as_string()->get();
  for (auto state : {InitialState::kMixed, InitialState::kPresegregated,
                     InitialState::kParticleList, InitialState::kFromFile}) {
    if (s == initial_name(state)) return state;
  }
  reject(key, show(n), "must be one of \"mixed\", \"presegregated\", \"particles\", \"file\"");
}

WallKind parse_wall(const std::string& key, const toml::node& n) {
  if (!n.is_string()) wrong_type(key, n, "a string");
  const std::string& s = n.as_string()->get();
  for (auto w : {WallKind::kImage, WallKind::kGrains})
    if (s == wall_name(w)) return w;
  reject(key, show(n), "must be one of \"image\", \"grains\"");
}

Species parse_species(const std::string& key, const toml::node& n) {
  if (!n.is_string()) wrong_type(key, n, "\"small\" or \"big\"");
  const std::string& s = n.as_string()->get();
  if (s == "small") return kSmall;
  if (s == "big") return kBig;
  reject(key, show(n), "must be \"small\" or \"big\"");
}

ParticleSpec read_particle(const toml::node& n, std::size_t index) {
  const std::string path = "particles[" + std::to_string(index) + "]";
  if (!n.is_table()) wrong_type(path, n, "a table");
  const TableReader t(*n.as_table(), path, "in [[particles]]");
  t.allow_only(kParticleKeys);
  ParticleSpec p;
  if (t.find("r") == nullptr) reject_key(t.key("r"), "required: the position [x, y, z]");
  t.read("r", p.r);
  t.read("v", p.v);
  t.read("w", p.w);
  t.read("diameter", p.diameter);
  if (const toml::node* s = t.find("species")) p.species = parse_species(t.key("species"), *s);
  return p;
}

std::vector<ParticleSpec> read_particles(const toml::node& n) {
  const auto* arr = n.as_array();
  if (arr == nullptr) wrong_type("particles", n, "an array of tables ([[particles]])");
  std::vector<ParticleSpec> out;
  out.reserve(arr->size());
  for (std::size_t i = 0; i < arr->size(); ++i) out.push_back(read_particle(*arr->get(i), i));
  return out;
}

void read_drum(const TableReader& t, DrumParams& d) {
  t.allow_only(kDrumKeys);
  t.read("diameter", d.diameter);
  t.read("length", d.length);
  t.read("omega", d.omega);
  t.read("periodic", d.periodic);
  if (const toml::node* w = t.find("wall")) d.wall = parse_wall(t.key("wall"), *w);
  t.read("wall_grain_diameter", d.wall_grain_diameter);
  if (t.find("wall_grain_diameter") && d.wall != WallKind::kGrains)
    reject_key(t.key("wall_grain_diameter"), "only used with drum.wall = \"grains\"");
}

void read_fill(const TableReader& t, FillParams& f, const toml::node* particles) {
  t.allow_only(kFillKeys);
  // n and rho come only from the file: a default for either would make "exactly one" moot.
  f.n.reset();
  f.rho.reset();
  t.read("n", f.n);
  t.read("rho", f.rho);
  t.read("b", f.b);
  t.read("big_fraction", f.big_fraction);
  t.read("blocks", f.blocks);
  t.read("initial_speed", f.initial_speed);
  if (const toml::node* s = t.find("seed")) f.seed = read_seed(t.key("seed"), *s);
  t.read("from_file", f.from_file);
  f.particles.clear();
  if (particles != nullptr) f.particles = read_particles(*particles);

  if (const toml::node* s = t.find("initial")) {
    f.initial = parse_initial(t.key("initial"), *s);
  } else if (particles != nullptr) {
    f.initial = InitialState::kParticleList;  // the list says what is meant
  } else if (!f.from_file.empty()) {
    f.initial = InitialState::kFromFile;
  }
}

// Defaults that depend on other keys: mu follows gamma_s unless given, and the wall
// coefficients (k_g_wall, gamma_s_wall_*, mu_wall_*) follow the particle-particle values
// (k_g, each species' own gamma_s / mu) unless given.
void read_forces(const TableReader& t, ForceParams& f) {
  t.allow_only(kForceKeys);
  t.read("k_n", f.k_n);
  t.read("gamma_n", f.gamma_n);
  t.read("k_g", f.k_g);
  f.k_g_wall = f.k_g;  // the paper's wall force has the same components and coefficients
  t.read("k_g_wall", f.k_g_wall);
  t.read("u_reset", f.u_reset);

  double ss = f.gamma_s[kSmall][kSmall], sb = f.gamma_s[kSmall][kBig], bb = f.gamma_s[kBig][kBig];
  t.read("gamma_s_ss", ss);
  t.read("gamma_s_sb", sb);
  t.read("gamma_s_bb", bb);
  f.gamma_s = {{{ss, sb}, {sb, bb}}};

  f.set_mu_from_gamma(0.5);
  double mu_sb = f.mu[kSmall][kBig];
  t.read("mu_ss", f.mu[kSmall][kSmall]);
  t.read("mu_sb", mu_sb);
  t.read("mu_bb", f.mu[kBig][kBig]);
  f.mu[kSmall][kBig] = f.mu[kBig][kSmall] = mu_sb;

  f.gamma_s_wall = {f.gamma_s[kSmall][kSmall], f.gamma_s[kBig][kBig]};
  f.mu_wall = {f.mu[kSmall][kSmall], f.mu[kBig][kBig]};
  t.read("gamma_s_wall_small", f.gamma_s_wall[kSmall]);
  t.read("gamma_s_wall_big", f.gamma_s_wall[kBig]);
  t.read("mu_wall_small", f.mu_wall[kSmall]);
  t.read("mu_wall_big", f.mu_wall[kBig]);

  t.read("normal_damping", f.normal_damping);
  t.read("sliding_friction", f.sliding_friction);
  t.read("tangential_spring", f.tangential_spring);
  t.read("wall_friction", f.wall_friction);
}

void read_output(const TableReader& t, OutputParams& o) {
  t.allow_only(kOutputKeys);
  t.read("sample_interval", o.sample_interval);
  t.read("axial_bin", o.axial_bin);
  t.read("radial_bin", o.radial_bin);
  t.read("checkpoint_interval", o.checkpoint_interval);
  t.read("checkpoints_kept", o.checkpoints_kept);
  t.read("snapshot_every", o.snapshot_every);
  t.read("author", o.author);
}

Scene scene_from_table(const toml::table& root) {
  Scene s = default_scene();
  const TableReader top(root, "", "at the top level");
  top.allow_only(kTopKeys);
  top.read("name", s.name);
  top.read("dt", s.dt);
  top.read("gravity", s.gravity);
  top.read("revolutions", s.revolutions);
  top.read("threads", s.threads);
  read_drum(top.sub_table("drum"), s.drum);
  read_fill(top.sub_table("fill"), s.fill, top.find("particles"));
  read_forces(top.sub_table("forces"), s.force);
  const TableReader neighbour = top.sub_table("neighbour");
  neighbour.allow_only(kNeighbourKeys);
  neighbour.read("skin", s.neighbour.skin);
  read_output(top.sub_table("output"), s.output);
  return s;
}

// " (line 12)" when the offending key is in the document.
std::string line_note(const toml::table& root, const std::string& key) {
  if (key.empty()) return {};
  const auto view = toml::at_path(root, key);
  if (!view) return {};
  const auto line = view.node()->source().begin.line;
  return line > 0 ? " (line " + std::to_string(line) + ")" : std::string();
}

// ---------------------------------------------------------------- validation

// Largest nominal particle diameter: big grains are b d_s at the top of their size range.
double max_diameter(const FillParams& f) {
  return std::max(1.0, f.b) * kSmallDiameter;
}

// The largest grain the run will hold: a particle list's own, else a lattice fill's b d_s.
double largest_diameter(const Scene& s) {
  if (s.fill.initial != InitialState::kParticleList) return max_diameter(s.fill);
  double d = 0;
  for (const ParticleSpec& p : s.fill.particles)
    if (std::isfinite(p.diameter)) d = std::max(d, p.diameter);
  return d > 0 ? d : max_diameter(s.fill);
}

void reject_control_characters(const std::string& key, const std::string& text) {
  for (const char c : text) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      reject(key, quote(text), "must not contain control characters");
  }
}

void validate_name(const std::string& name) {
  if (name.empty()) reject_key("name", "must not be empty");
  reject_control_characters("name", name);
}

void validate_run(const Scene& s) {
  validate_name(s.name);
  check_real("dt", s.dt, {0, 0.1, true, false});
  check_real("gravity", s.gravity, kNonNegative);
  check_real("revolutions", s.revolutions, kPositive);
  check_int("threads", s.threads, 0, kMaxThreads, "0: all available cores");
}

// The cell list must stay within detail::kMaxGridCells cells of (d_max + skin) / kReach; the
// message gives the largest L for the given D, or D for the given L, that keeps it.
void validate_grid_size(const Scene& s) {
  const DrumParams& d = s.drum;
  const double cutoff = largest_diameter(s) + s.neighbour.skin;
  if (detail::grid_fits(d.diameter, d.length, d.periodic, cutoff)) return;
  const double cell = cutoff / detail::NeighbourList::kReach;
  const double cells = detail::grid_cells(d.diameter, d.length, d.periodic, cutoff);
  const double across = std::ceil(d.diameter / cell);
  const double along = cells / (across * across);
  const double layers = std::floor(detail::kMaxGridCells / (across * across));
  const std::string why = "the cell list (cells of edge " + format_approx(cell) + ") would need " +
                          format_approx(cells) + " cells, more than 2^30";
  // The largest value that fits, stepped down past any rounding in ceil(value / cell).
  const auto largest = [&](double v, auto fits) {
    while (v > 0 && !fits(v)) v = std::nextafter(v, 0.0);
    return v;
  };
  // Name the longer dimension, unless no length would fit this diameter.
  const double min_layers = d.periodic ? 2 * detail::NeighbourList::kReach + 2 : 1;
  if (layers < min_layers || d.diameter > d.length) {
    const double d_max =
        largest(std::floor(std::sqrt(detail::kMaxGridCells / along)) * cell,
                [&](double v) { return detail::grid_fits(v, d.length, d.periodic, cutoff); });
    reject("drum.diameter", format_number(d.diameter),
           "with drum.length = " + format_number(d.length) + " " + why +
               "; allowed range for this length: at most " + format_number(d_max));
  }
  const double l_max = largest(layers * cell, [&](double v) {
    return detail::grid_fits(d.diameter, v, d.periodic, cutoff);
  });
  reject("drum.length", format_number(d.length),
         "with drum.diameter = " + format_number(d.diameter) + " " + why +
             "; allowed range for this diameter: at most " + format_number(l_max));
}

void validate_drum(const Scene& s) {
  const DrumParams& d = s.drum;
  const double big = max_diameter(s.fill);
  check_real("drum.diameter", d.diameter, {2 * big + 1, kInf, true, true},
             "more than 2 b d_s + 1, so the largest particles fit inside the soft wall");
  if (d.periodic) {
    // The cell list must tile the period with the stencil never meeting a pair from both
    // sides (neighbour_list.hpp): about 3 interaction ranges d_max + skin.
    const double cutoff = largest_diameter(s) + s.neighbour.skin;
    check_real("drum.length", d.length, kPositive);
    if (!detail::periodic_length_fits(d.length, cutoff))
      reject("drum.length", format_number(d.length),
             "allowed range [" + format_number(3 * cutoff) +
                 ", inf) (periodic: at least 3 (d_max + skin), d_max the largest grain "
                 "diameter, so that no pair meets across the seam twice)");
  } else {
    check_real("drum.length", d.length, {big + 1, kInf, true, true},
               "more than b d_s + 1, so the largest particles fit between the soft end caps");
  }
  validate_grid_size(s);
  check_real("drum.omega", d.omega, kAnyFinite);
  if (d.omega == 0)
    reject("drum.omega", "0",
           "must be non-zero: the run length is counted in revolutions (negative turns the "
           "drum the other way)");
  if (d.wall == WallKind::kGrains) {
    // The lattice's holes let through a sphere of about (sqrt 2 - 1) d_w: keep that below the
    // smallest grain of a Table I fill (d_s - 0.2 = 0.92).
    check_real("drum.wall_grain_diameter", d.wall_grain_diameter, {0.2, 2.0, false, false},
               "so that no grain fits through the lattice's holes (about 0.41 d_w wide)");
  }
}

// Exactly one of n / rho for lattice fills; none where the particles come from elsewhere.
void validate_count_source(const FillParams& f) {
  const bool lattice =
      f.initial == InitialState::kMixed || f.initial == InitialState::kPresegregated;
  const std::string initial = quote(initial_name(f.initial));
  if (lattice) {
    if (f.n && f.rho) reject_key("fill.rho", "give only one of fill.n and fill.rho");
    if (!f.n && !f.rho)
      reject_key("fill.n", "one of fill.n or fill.rho is required for fill.initial = " + initial);
  } else {
    const std::string why = "not used with fill.initial = " + initial + ", which sets N itself";
    if (f.n) reject_key("fill.n", why);
    if (f.rho) reject_key("fill.rho", why);
  }
  if (f.initial != InitialState::kParticleList && !f.particles.empty())
    reject_key("particles", "a particle list is given but fill.initial = " + initial +
                                " (use initial = \"particles\")");
  if (f.initial == InitialState::kParticleList && f.particles.empty())
    reject_key("particles", "fill.initial = \"particles\" needs at least one [[particles]] entry");
  if (f.initial != InitialState::kFromFile && !f.from_file.empty())
    reject_key("fill.from_file",
               "given but fill.initial = " + initial + " (use initial = \"file\")");
  if (f.initial == InitialState::kFromFile && f.from_file.empty())
    reject_key("fill.from_file", "required for fill.initial = \"file\": a snapshot or checkpoint");
}

// The lattice fill must be placeable: N in range and N v_mean <= 0.62 V_eff.
void validate_lattice_count(const Scene& s) {
  const FillParams& f = s.fill;
  const std::string key = f.n ? "fill.n" : "fill.rho";
  const std::string shown = f.n ? std::to_string(*f.n) : format_number(*f.rho);
  if (f.n) check_int(key, *f.n, 1, kMaxParticles);
  if (f.rho) check_real(key, *f.rho, {0, 0.7, true, false});

  const std::int64_t n = resolved_particle_count(s);
  if (n < 1 || n > kMaxParticles)
    reject(key, shown,
           "gives N = " + std::to_string(n) + " particles; allowed N range [1, " +
               std::to_string(kMaxParticles) + "]");
  const double v_mean = nominal_mean_volume(f);
  const double capacity = kMaxPackingFraction * effective_drum_volume(s.drum);
  const double solid = static_cast<double>(n) * v_mean;
  if (solid > capacity) {
    reject(key, shown,
           "the particles cannot fit: N v_mean = " + format_approx(solid) + " exceeds " +
               format_number(kMaxPackingFraction) + " of the effective drum volume (" +
               format_approx(capacity) + "); at most N = " +
               std::to_string(static_cast<std::int64_t>(capacity / v_mean)) + " fit");
  }
}

void validate_fill(const Scene& s) {
  const FillParams& f = s.fill;
  if (f.big_fraction) check_real("fill.big_fraction", *f.big_fraction, {0, 1, false, false});
  // Only a presegregated start uses blocks; there each must hold a big particle's length.
  if (f.initial == InitialState::kPresegregated) {
    // Blocks alternate small, big, small, ...: one block would hold no big grain.
    const auto max_blocks = static_cast<std::int64_t>(s.drum.length / max_diameter(f));
    if (max_blocks < 2)
      reject("fill.blocks", std::to_string(f.blocks),
             "a presegregated start needs at least 2 blocks, each at least b d_s long, and "
             "drum.length = " +
                 format_number(s.drum.length) + " holds fewer");
    check_int("fill.blocks", f.blocks, 2, max_blocks,
              "at least one small and one big block, each at least b d_s long");
  } else {
    check_int("fill.blocks", f.blocks, 1, INT_MAX);
  }
  check_real("fill.initial_speed", f.initial_speed, kNonNegative);
  validate_count_source(f);
  if (f.initial == InitialState::kMixed || f.initial == InitialState::kPresegregated)
    validate_lattice_count(s);
}

void validate_particle(const Scene& s, const ParticleSpec& p, std::size_t i) {
  const std::string path = "particles[" + std::to_string(i) + "]";
  const auto vec_ok = [](const std::array<double, 3>& a) {
    return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]);
  };
  if (!vec_ok(p.r)) reject(path + ".r", format_vec3(p.r), "components must be finite numbers");
  if (!vec_ok(p.v)) reject(path + ".v", format_vec3(p.v), "components must be finite numbers");
  if (!vec_ok(p.w)) reject(path + ".w", format_vec3(p.w), "components must be finite numbers");
  check_real(path + ".diameter", p.diameter, kPositive);
  if (p.species != kSmall && p.species != kBig)
    reject(path + ".species", std::to_string(int(p.species)), "must be \"small\" or \"big\"");

  const double r_max = s.drum.diameter / 2 - p.diameter / 2;
  const double r = std::hypot(p.r[0], p.r[1]);
  if (!(r < r_max))
    reject(path + ".r", format_vec3(p.r),
           "outside the drum: distance from the axis " + format_approx(r) +
               " must be below D/2 - d/2 = " + format_approx(r_max));
  // A flat cap pushes while a centre is within d of it; the same half-diameter margin as the
  // curved wall keeps the start below the overlap that counts as a blow-up.
  const double z_lo = p.diameter / 2, z_hi = s.drum.length - p.diameter / 2;
  if (!s.drum.periodic && !(p.r[2] > z_lo && p.r[2] < z_hi))
    reject(path + ".r", format_vec3(p.r),
           "outside the drum: z must lie in (d/2, L - d/2) = (" + format_approx(z_lo) + ", " +
               format_approx(z_hi) + ")");
}

void validate_particles(const Scene& s) {
  const auto& list = s.fill.particles;
  if (list.size() > static_cast<std::size_t>(kMaxParticles))
    reject_key("particles", std::to_string(list.size()) + " particles; at most " +
                                std::to_string(kMaxParticles) + " allowed");
  double solid = 0;
  for (std::size_t i = 0; i < list.size(); ++i) {
    validate_particle(s, list[i], i);
    solid += std::numbers::pi / 6 * std::pow(list[i].diameter, 3);
  }
  const double capacity = kMaxPackingFraction * effective_drum_volume(s.drum);
  if (solid > capacity)
    reject_key("particles", "the particles cannot fit: their volume " + format_approx(solid) +
                                " exceeds 0.62 of the effective drum volume (" +
                                format_approx(capacity) + ")");
}

void validate_pair_matrix(const std::string& prefix, const std::array<std::array<double, 2>, 2>& m,
                          Interval range) {
  check_real(prefix + "_ss", m[kSmall][kSmall], range);
  check_real(prefix + "_sb", m[kSmall][kBig], range);
  check_real(prefix + "_bb", m[kBig][kBig], range);
  // The file has one sb key; a non-symmetric matrix could not be written or meant.
  if (m[kSmall][kBig] != m[kBig][kSmall])
    reject(prefix + "_sb", format_number(m[kSmall][kBig]),
           "must equal the big-small value " + format_number(m[kBig][kSmall]) +
               " (the matrix is symmetric)");
}

void validate_forces(const ForceParams& f) {
  check_real("forces.k_n", f.k_n, kPositive);
  check_real("forces.gamma_n", f.gamma_n, kNonNegative);
  check_real("forces.k_g", f.k_g, kNonNegative);
  check_real("forces.k_g_wall", f.k_g_wall, kNonNegative);
  check_real("forces.u_reset", f.u_reset, kPositive);
  validate_pair_matrix("forces.gamma_s", f.gamma_s, kNonNegative);
  validate_pair_matrix("forces.mu", f.mu, kFrictionRange);
  check_real("forces.gamma_s_wall_small", f.gamma_s_wall[kSmall], kNonNegative);
  check_real("forces.gamma_s_wall_big", f.gamma_s_wall[kBig], kNonNegative);
  check_real("forces.mu_wall_small", f.mu_wall[kSmall], kFrictionRange);
  check_real("forces.mu_wall_big", f.mu_wall[kBig], kFrictionRange);
}

void validate_output(const Scene& s) {
  const OutputParams& o = s.output;
  check_real("output.sample_interval", o.sample_interval, kPositive);
  check_real("output.axial_bin", o.axial_bin,
             {s.drum.length / kMaxProfileBins, s.drum.length, false, false},
             "at most L, and at least L / 100000: no more than 100000 slices");
  check_real("output.radial_bin", o.radial_bin,
             {s.drum.diameter / kMaxProfileBins, s.drum.diameter / 2, false, false},
             "at most D/2, and at least D / 100000: no more than 100000 bins");
  // The counts as the profiles make them (round(L / w) slices, ceil(D / bin) bins): at the
  // bound itself rounding can give one more.
  if (axial_slice_count(s.drum.length, o.axial_bin) > kMaxProfileBins)
    reject("output.axial_bin", format_number(o.axial_bin),
           "gives more than 100000 axial slices; allowed range: a little above L / 100000");
  if (std::ceil(s.drum.diameter / o.radial_bin) > kMaxProfileBins)
    reject("output.radial_bin", format_number(o.radial_bin),
           "gives more than 100000 radial bins; allowed range: a little above D / 100000");
  check_real("output.checkpoint_interval", o.checkpoint_interval, kPositive);
  check_int("output.checkpoints_kept", o.checkpoints_kept, 1, kMaxCheckpointsKept);
  check_int("output.snapshot_every", o.snapshot_every, 0, INT_MAX, "0: no snapshots");
  reject_control_characters("output.author", o.author);
  // HDF5 keeps the attribute in the object header, which holds 64 KiB; a name is far shorter.
  if (o.author.size() > kMaxAuthorBytes)
    reject("output.author", quote(o.author.substr(0, 40)) + "...",
           "is " + std::to_string(o.author.size()) + " bytes long; allowed: at most " +
               std::to_string(kMaxAuthorBytes));
}

// ---------------------------------------------------------------- writing TOML

class TomlWriter {
 public:
  void comment(std::string_view text) { out_ += "# " + std::string(text) + "\n"; }
  void table(std::string_view name) { out_ += "\n[" + std::string(name) + "]\n"; }
  void array_table(std::string_view name) { out_ += "\n[[" + std::string(name) + "]]\n"; }
  void real(std::string_view k, double v) { line(k, format_toml_float(v)); }
  void integer(std::string_view k, std::int64_t v) { line(k, std::to_string(v)); }
  void boolean(std::string_view k, bool v) { line(k, v ? "true" : "false"); }
  void string(std::string_view k, std::string_view v) { line(k, quote(v)); }
  void vec3(std::string_view k, const std::array<double, 3>& v) { line(k, format_vec3(v)); }
  std::string take() { return std::move(out_); }

 private:
  void line(std::string_view k, const std::string& value) {
    out_ += std::string(k) + " = " + value + "\n";
  }
  std::string out_;
};

void write_fill(TomlWriter& w, const FillParams& f) {
  w.table("fill");
  if (f.n) w.integer("n", *f.n);
  if (f.rho) w.real("rho", *f.rho);
  w.real("b", f.b);
  if (f.big_fraction)
    w.real("big_fraction", *f.big_fraction);
  else if (f.initial != InitialState::kParticleList && f.initial != InitialState::kFromFile)
    w.comment("big_fraction unset: equal volumes of big and small, 1 / (1 + b^3) = " +
              format_toml_float(big_number_fraction(f)));
  w.string("initial", initial_name(f.initial));
  w.integer("blocks", f.blocks);
  w.real("initial_speed", f.initial_speed);
  if (f.seed <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    w.integer("seed", static_cast<std::int64_t>(f.seed));
  else
    w.string("seed", std::to_string(f.seed));
  if (!f.from_file.empty()) w.string("from_file", f.from_file);
}

void write_forces(TomlWriter& w, const ForceParams& f) {
  w.table("forces");
  w.real("k_n", f.k_n);
  w.real("gamma_n", f.gamma_n);
  w.real("k_g", f.k_g);
  w.real("k_g_wall", f.k_g_wall);
  w.real("u_reset", f.u_reset);
  w.real("gamma_s_ss", f.gamma_s[kSmall][kSmall]);
  w.real("gamma_s_sb", f.gamma_s[kSmall][kBig]);
  w.real("gamma_s_bb", f.gamma_s[kBig][kBig]);
  w.real("mu_ss", f.mu[kSmall][kSmall]);
  w.real("mu_sb", f.mu[kSmall][kBig]);
  w.real("mu_bb", f.mu[kBig][kBig]);
  w.real("gamma_s_wall_small", f.gamma_s_wall[kSmall]);
  w.real("gamma_s_wall_big", f.gamma_s_wall[kBig]);
  w.real("mu_wall_small", f.mu_wall[kSmall]);
  w.real("mu_wall_big", f.mu_wall[kBig]);
  w.boolean("normal_damping", f.normal_damping);
  w.boolean("sliding_friction", f.sliding_friction);
  w.boolean("tangential_spring", f.tangential_spring);
  w.boolean("wall_friction", f.wall_friction);
}

void write_particles(TomlWriter& w, const std::vector<ParticleSpec>& list) {
  for (const ParticleSpec& p : list) {
    w.array_table("particles");
    w.vec3("r", p.r);
    w.vec3("v", p.v);
    w.vec3("w", p.w);
    w.real("diameter", p.diameter);
    w.string("species", p.species == kBig ? "big" : "small");
  }
}

std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError("", path.string() + ": cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SceneError("", path.string() + ": error reading scene file");
  return text.str();
}

}  // namespace

// ---------------------------------------------------------------- public API

void validate_scene(const Scene& s) {
  validate_run(s);
  // b and skin first: the drum bounds depend on them.
  check_real("fill.b", s.fill.b, {0, 4, true, false});
  check_real("neighbour.skin", s.neighbour.skin, {0.05, 2, true, false});
  validate_drum(s);
  validate_fill(s);
  validate_particles(s);
  validate_forces(s.force);
  validate_output(s);
}

Scene parse_scene(std::string_view toml_text, std::string_view source) {
  const std::string src(source);
  toml::table root;
  try {
    root = toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    const auto& at = e.source().begin;
    throw SceneError("", src + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                             ": TOML syntax error: " + std::string(e.description()));
  }
  try {
    Scene scene = scene_from_table(root);
    validate_scene(scene);
    return scene;
  } catch (const SceneError& e) {
    throw SceneError(e.key(), src + ": " + e.what() + line_note(root, e.key()));
  }
}

Scene load_scene_file(const std::filesystem::path& path) {
  Scene scene = parse_scene(read_text_file(path), path.string());
  std::filesystem::path from(scene.fill.from_file);
  if (!from.empty() && from.is_relative())
    scene.fill.from_file = (path.parent_path() / from).lexically_normal().string();
  return scene;
}

std::string scene_file_line_note(const std::filesystem::path& path, const std::string& key) {
  try {
    return line_note(toml::parse(read_text_file(path), path.string()), key);
  } catch (const std::exception&) {
    return {};  // the file has changed or gone since it was read: no line to point to
  }
}

std::string scene_to_toml(const Scene& s) {
  TomlWriter w;
  w.comment("grancyl scene file (reference: docs/scene-file.md)");
  w.string("name", s.name);
  w.real("dt", s.dt);
  w.real("gravity", s.gravity);
  w.real("revolutions", s.revolutions);
  w.integer("threads", s.threads);
  w.table("drum");
  w.real("diameter", s.drum.diameter);
  w.real("length", s.drum.length);
  w.real("omega", s.drum.omega);
  w.boolean("periodic", s.drum.periodic);
  w.string("wall", wall_name(s.drum.wall));
  // d_w means something only for the lattice (and is refused otherwise).
  if (s.drum.wall != WallKind::kImage) w.real("wall_grain_diameter", s.drum.wall_grain_diameter);
  write_fill(w, s.fill);
  write_forces(w, s.force);
  w.table("neighbour");
  w.real("skin", s.neighbour.skin);
  w.table("output");
  w.real("sample_interval", s.output.sample_interval);
  w.real("axial_bin", s.output.axial_bin);
  w.real("radial_bin", s.output.radial_bin);
  w.real("checkpoint_interval", s.output.checkpoint_interval);
  w.integer("checkpoints_kept", s.output.checkpoints_kept);
  w.integer("snapshot_every", s.output.snapshot_every);
  // Written only when set, so the scene text of runs without it is as before.
  if (!s.output.author.empty()) w.string("author", s.output.author);
  write_particles(w, s.fill.particles);
  return w.take();
}

}  // namespace grancyl
