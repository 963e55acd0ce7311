// Scene -> TOML scene file: every field written out, so the text alone reproduces the run.
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "grancyl/fill.hpp"
#include "grancyl/scene_file.hpp"
#include "scene_text.hpp"

namespace grancyl {

namespace {

using detail::scene_text::format_toml_float;
using detail::scene_text::format_vec3;
using detail::scene_text::quote;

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

}  // namespace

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
