#include "grancyl/io/scene_fields.hpp"

#include <charconv>
#include <cstdint>
#include <cstdio>
#include <map>

#include "fnv1a.hpp"

namespace grancyl::io {

namespace {

std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

std::string flag(bool b) {
  return b ? "true" : "false";
}

// FNV-1a over the exact bits of the list: equal hash text means (practically) equal lists.
std::string particle_list_digest(const std::vector<ParticleSpec>& ps) {
  detail::Fnv1a h;
  for (const auto& p : ps) {
    h.mix(p.r.data(), sizeof p.r);
    h.mix(p.v.data(), sizeof p.v);
    h.mix(p.w.data(), sizeof p.w);
    h.mix(&p.diameter, sizeof p.diameter);
    const auto s = static_cast<std::uint8_t>(p.species);
    h.mix(&s, 1);
  }
  return std::to_string(ps.size()) + " particles, fnv1a " + h.hex();
}

}  // namespace

std::vector<SceneField> physics_fields(const Scene& s) {
  const auto& d = s.drum;
  const auto& f = s.force;
  const auto& fl = s.fill;
  // Keys are the scene file's (docs/scene-file.md), so a refusal names what to edit.
  std::vector<SceneField> out{
      {"dt", num(s.dt)},
      {"gravity", num(s.gravity)},
      {"drum.diameter", num(d.diameter)},
      {"drum.length", num(d.length)},
      {"drum.omega", num(d.omega)},
      {"drum.periodic", flag(d.periodic)},
      {"fill.n", fl.n ? std::to_string(*fl.n) : "(unset)"},
      {"fill.rho", fl.rho ? num(*fl.rho) : "(unset)"},
      {"fill.b", num(fl.b)},
      {"fill.big_fraction", fl.big_fraction ? num(*fl.big_fraction) : "(unset)"},
      {"fill.initial", std::string(initial_name(fl.initial))},
      {"fill.blocks", std::to_string(fl.blocks)},
      {"fill.initial_speed", num(fl.initial_speed)},
      {"fill.seed", std::to_string(fl.seed)},
      {"fill.from_file", fl.from_file},
      {"particles", particle_list_digest(fl.particles)},
      {"forces.k_n", num(f.k_n)},
      {"forces.gamma_n", num(f.gamma_n)},
      {"forces.k_g", num(f.k_g)},
      {"forces.k_g_wall", num(f.k_g_wall)},
      {"forces.u_reset", num(f.u_reset)},
      {"forces.gamma_s_ss", num(f.gamma_s[0][0])},
      {"forces.gamma_s_sb", num(f.gamma_s[0][1])},
      {"forces.gamma_s_bs", num(f.gamma_s[1][0])},
      {"forces.gamma_s_bb", num(f.gamma_s[1][1])},
      {"forces.mu_ss", num(f.mu[0][0])},
      {"forces.mu_sb", num(f.mu[0][1])},
      {"forces.mu_bs", num(f.mu[1][0])},
      {"forces.mu_bb", num(f.mu[1][1])},
      {"forces.gamma_s_wall_small", num(f.gamma_s_wall[0])},
      {"forces.gamma_s_wall_big", num(f.gamma_s_wall[1])},
      {"forces.mu_wall_small", num(f.mu_wall[0])},
      {"forces.mu_wall_big", num(f.mu_wall[1])},
      {"forces.normal_damping", flag(f.normal_damping)},
      {"forces.sliding_friction", flag(f.sliding_friction)},
      {"forces.tangential_spring", flag(f.tangential_spring)},
      {"forces.wall_friction", flag(f.wall_friction)},
      {"neighbour.skin", num(s.neighbour.skin)},
  };
  // Only when set, so checkpoints written before the option existed still match image walls.
  if (d.wall != WallKind::kImage) {
    out.push_back({"drum.wall", std::string(wall_name(d.wall))});
    out.push_back({"drum.wall_grain_diameter", num(d.wall_grain_diameter)});
  }
  return out;
}

std::string fields_to_text(const std::vector<SceneField>& fields) {
  std::string t;
  for (const auto& f : fields) t += f.key + " = " + f.value + "\n";
  return t;
}

std::vector<SceneField> fields_from_text(const std::string& text) {
  std::vector<SceneField> out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(pos, end - pos);
    const std::size_t eq = line.find(" = ");
    if (eq != std::string::npos) out.push_back({line.substr(0, eq), line.substr(eq + 3)});
    pos = end + 1;
  }
  return out;
}

bool first_difference(const std::vector<SceneField>& left, const std::vector<SceneField>& right,
                      FieldDifference& out) {
  std::map<std::string, std::string> r;
  for (const auto& f : right) r[f.key] = f.value;
  for (const auto& f : left) {
    auto it = r.find(f.key);
    const std::string rv = it == r.end() ? "(absent)" : it->second;
    if (rv != f.value) {
      out = {f.key, f.value, rv};
      return true;
    }
    if (it != r.end()) r.erase(it);
  }
  if (!r.empty()) {
    out = {r.begin()->first, "(absent)", r.begin()->second};
    return true;
  }
  return false;
}

}  // namespace grancyl::io
