// TOML scene files -> Scene (writing: scene_writer.cpp; the checks: scene_validation.cpp).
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
#include <fstream>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "scene_text.hpp"

namespace grancyl {

SceneError::SceneError(std::string key, const std::string& message)
    : std::runtime_error(message), key_(std::move(key)) {}

namespace {

using detail::scene_text::check_int;
using detail::scene_text::format_toml_float;
using detail::scene_text::quote;
using detail::scene_text::reject;
using detail::scene_text::reject_key;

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

std::string join(KeyList keys) {
  std::string out;
  for (const auto k : keys) {
    if (!out.empty()) out += ", ";
    out += k;
  }
  return out;
}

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

// A key written in the wrong table ("omega" at the top level, "dt" in [drum]) is named with
// the table it belongs in; `path` is the table it was found in ("" for the top level).
std::string belongs_elsewhere(std::string_view key, std::string_view path) {
  struct Table {
    std::string_view name;
    KeyList keys;
  };
  const Table tables[] = {
      {"", kTopKeys},         {"drum", kDrumKeys},           {"fill", kFillKeys},
      {"forces", kForceKeys}, {"neighbour", kNeighbourKeys}, {"output", kOutputKeys}};
  for (const Table& t : tables) {
    if (t.name == path || std::find(t.keys.begin(), t.keys.end(), key) == t.keys.end()) continue;
    if (t.name.empty())
      return " (it belongs at the top level, before any [table]: " + std::string(key) + ")";
    return " (it belongs in [" + std::string(t.name) + "]: " + std::string(t.name) + "." +
           std::string(key) + ")";
  }
  return {};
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
  if (arr == nullptr) wrong_type(key, n, kWant);
  if (arr->size() != 3)
    reject(key, show(n),
           "must be " + std::string(kWant) + ", not an array of " + std::to_string(arr->size()));
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    const std::optional<double> v = as_number(*arr->get(i));
    if (!v)
      reject(key, show(n),
             "must be " + std::string(kWant) + "; component " + std::to_string(i + 1) + " is " +
                 std::string(type_name(*arr->get(i))));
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
      std::string hint = belongs_elsewhere(name, path_);
      if (hint.empty()) hint = did_you_mean(name, allowed);
      reject_key(key(name),
                 "unknown key" + hint + "; allowed keys " + label_ + ": " + join(allowed));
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

std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError("", path.string() + ": cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SceneError("", path.string() + ": error reading scene file");
  return text.str();
}

}  // namespace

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

}  // namespace grancyl
