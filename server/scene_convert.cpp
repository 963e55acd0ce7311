#include "scene_convert.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <utility>

#include "artifacts.hpp"
#include "errors.hpp"
#include "grancyl/scene_file.hpp"
#include "ids.hpp"

namespace grancyl::server {
namespace v1 = grancyl::v1;
namespace {

std::array<double, 3> vec3(const v1::Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

void apply_pair(const v1::SpeciesPairConfig& c, std::array<std::array<double, 2>, 2>& m) {
  if (c.has_small_small()) m[kSmall][kSmall] = c.small_small();
  if (c.has_small_big()) m[kSmall][kBig] = m[kBig][kSmall] = c.small_big();
  if (c.has_big_big()) m[kBig][kBig] = c.big_big();
}

void apply_species(const v1::PerSpeciesConfig& c, std::array<double, 2>& a) {
  if (c.has_small()) a[kSmall] = c.small();
  if (c.has_big()) a[kBig] = c.big();
}

// Dependent defaults as in a scene file's [forces] table: k_g_wall follows k_g, mu follows
// gamma_s, and the wall's gamma_s / mu follow each species' own pair values. A value follows
// the field this request changes unless the request gives it too, or the base (the TOML part)
// had set it to something other than what it would have followed. Without this a request with
// k_g = 0 (runs M-O) would keep the default wall spring of 500.
void apply_force(const v1::ForceConfig& c, ForceParams& f) {
  const ForceParams base = f;
  ForceParams base_derived = base;  // what each dependent value was if it followed
  base_derived.set_mu_from_gamma(0.5);
  if (c.has_k_n()) f.k_n = c.k_n();
  if (c.has_gamma_n()) f.gamma_n = c.gamma_n();
  if (c.has_u_reset()) f.u_reset = c.u_reset();
  if (c.has_k_g()) {
    f.k_g = c.k_g();
    if (base.k_g_wall == base.k_g) f.k_g_wall = f.k_g;
  }
  if (c.has_k_g_wall()) f.k_g_wall = c.k_g_wall();
  if (c.has_gamma_s()) {
    apply_pair(c.gamma_s(), f.gamma_s);
    ForceParams derived = f;
    derived.set_mu_from_gamma(0.5);
    for (int a = 0; a < kNumSpecies; ++a)
      for (int b = 0; b < kNumSpecies; ++b)
        if (base.mu[a][b] == base_derived.mu[a][b]) f.mu[a][b] = derived.mu[a][b];
  }
  if (c.has_mu()) apply_pair(c.mu(), f.mu);
  if (c.has_mu_from_gamma_max()) f.set_mu_from_gamma(c.mu_from_gamma_max());
  for (int k = 0; k < kNumSpecies; ++k) {
    if (base.gamma_s_wall[k] == base.gamma_s[k][k]) f.gamma_s_wall[k] = f.gamma_s[k][k];
    if (base.mu_wall[k] == base.mu[k][k]) f.mu_wall[k] = f.mu[k][k];
  }
  if (c.has_gamma_s_wall()) apply_species(c.gamma_s_wall(), f.gamma_s_wall);
  if (c.has_mu_wall()) apply_species(c.mu_wall(), f.mu_wall);
  if (c.has_normal_damping()) f.normal_damping = c.normal_damping();
  if (c.has_sliding_friction()) f.sliding_friction = c.sliding_friction();
  if (c.has_tangential_spring()) f.tangential_spring = c.tangential_spring();
  if (c.has_wall_friction()) f.wall_friction = c.wall_friction();
}

void apply_fill(const v1::FillConfig& c, FillParams& f) {
  // n and rho are alternatives: setting one clears the other unless both are set.
  if (c.has_n()) {
    f.n = c.n();
    if (!c.has_rho()) f.rho.reset();
  }
  if (c.has_rho()) {
    f.rho = c.rho();
    if (!c.has_n()) f.n.reset();
  }
  if (c.has_b()) f.b = c.b();
  if (c.has_big_fraction()) f.big_fraction = c.big_fraction();
  if (c.has_blocks()) f.blocks = c.blocks();
  if (c.has_initial_speed()) f.initial_speed = c.initial_speed();
  if (c.has_seed()) f.seed = c.seed();
  if (c.particles_size() > 0) {
    f.particles.clear();
    for (const v1::ParticleSpec& p : c.particles()) {
      // A value no enumerator names (a newer client, a typo through JSON): refuse, not guess.
      if (p.species() != v1::SPECIES_SMALL && p.species() != v1::SPECIES_BIG)
        throw ServiceError(ErrorCode::kInvalidArgument,
                           "scene.fill.particles[" + std::to_string(f.particles.size()) +
                               "].species = " + std::to_string(p.species()) +
                               ": must be SPECIES_SMALL (0) or SPECIES_BIG (1)");
      ParticleSpec q;
      q.r = vec3(p.r());
      q.v = vec3(p.v());
      q.w = vec3(p.w());
      q.diameter = p.diameter();
      q.species = p.species() == v1::SPECIES_BIG ? kBig : kSmall;
      f.particles.push_back(q);
    }
  }
  if (c.has_from_file()) f.from_file = c.from_file();
  switch (c.initial()) {
    case v1::INITIAL_STATE_MIXED:
      f.initial = InitialState::kMixed;
      break;
    case v1::INITIAL_STATE_PRESEGREGATED:
      f.initial = InitialState::kPresegregated;
      break;
    case v1::INITIAL_STATE_PARTICLE_LIST:
      f.initial = InitialState::kParticleList;
      break;
    case v1::INITIAL_STATE_FROM_FILE:
      f.initial = InitialState::kFromFile;
      break;
    case v1::INITIAL_STATE_UNSPECIFIED:
      // A particle list or a file given here implies its initial state.
      if (c.particles_size() > 0) f.initial = InitialState::kParticleList;
      if (c.has_from_file()) f.initial = InitialState::kFromFile;
      break;
    default:
      throw ServiceError(
          ErrorCode::kInvalidArgument,
          "scene.fill.initial = " + std::to_string(c.initial()) +
              ": not an InitialState (1 mixed, 2 presegregated, 3 particle list, "
              "4 from file; 0 or unset: the base scene's, or what a particle list or file "
              "implies)");
  }
  // Particles from a list or file have their own count.
  const bool external =
      f.initial == InitialState::kParticleList || f.initial == InitialState::kFromFile;
  if (external && !c.has_n()) f.n.reset();
  if (external && !c.has_rho()) f.rho.reset();
  if (external && !c.has_big_fraction()) f.big_fraction.reset();
}

// "<key>..." -> "<field>...": the message with its leading key replaced.
constexpr int kMaxProfileBins = 4096;

std::string format_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string rename_key(const std::string& what, const std::string& key, const std::string& field) {
  if (!key.empty() && what.starts_with(key)) return field + what.substr(key.size());
  return key.empty() ? what : field + ": " + what;
}

}  // namespace

void apply_scene_config(const v1::SceneConfig& c, Scene& s) {
  if (c.has_name()) s.name = c.name();
  if (c.has_drum()) {
    const v1::DrumConfig& d = c.drum();
    if (d.has_diameter()) s.drum.diameter = d.diameter();
    if (d.has_length()) s.drum.length = d.length();
    if (d.has_omega()) s.drum.omega = d.omega();
    if (d.has_periodic()) s.drum.periodic = d.periodic();
    if (d.has_wall()) {
      if (d.wall() == wall_name(WallKind::kImage))
        s.drum.wall = WallKind::kImage;
      else if (d.wall() == wall_name(WallKind::kGrains))
        s.drum.wall = WallKind::kGrains;
      else
        throw ServiceError(
            ErrorCode::kInvalidArgument,
            "scene.drum.wall = \"" + d.wall() + "\": must be one of \"image\", \"grains\"");
    }
    if (d.has_wall_grain_diameter()) {
      if (s.drum.wall != WallKind::kGrains)
        throw ServiceError(
            ErrorCode::kInvalidArgument,
            "scene.drum.wall_grain_diameter: only used with scene.drum.wall = \"grains\"");
      s.drum.wall_grain_diameter = d.wall_grain_diameter();
    }
  }
  if (c.has_force()) apply_force(c.force(), s.force);
  if (c.has_fill()) apply_fill(c.fill(), s.fill);
  if (c.has_neighbour() && c.neighbour().has_skin()) s.neighbour.skin = c.neighbour().skin();
  if (c.has_output()) {
    const v1::OutputConfig& o = c.output();
    if (o.has_sample_interval()) s.output.sample_interval = o.sample_interval();
    if (o.has_axial_bin()) s.output.axial_bin = o.axial_bin();
    if (o.has_radial_bin()) s.output.radial_bin = o.radial_bin();
    if (o.has_checkpoint_interval()) s.output.checkpoint_interval = o.checkpoint_interval();
    if (o.has_checkpoints_kept()) s.output.checkpoints_kept = o.checkpoints_kept();
    if (o.has_snapshot_every()) s.output.snapshot_every = o.snapshot_every();
    if (o.has_author()) s.output.author = o.author();
  }
  if (c.has_gravity()) s.gravity = c.gravity();
  if (c.has_dt()) s.dt = c.dt();
  if (c.has_revolutions()) s.revolutions = c.revolutions();
  if (c.has_threads()) s.threads = c.threads();
}

std::string proto_field_of_scene_key(std::string_view key) {
  static constexpr std::pair<std::string_view, std::string_view> kForces[] = {
      {"gamma_s_ss", "gamma_s.small_small"},
      {"gamma_s_sb", "gamma_s.small_big"},
      {"gamma_s_bb", "gamma_s.big_big"},
      {"mu_ss", "mu.small_small"},
      {"mu_sb", "mu.small_big"},
      {"mu_bb", "mu.big_big"},
      {"gamma_s_wall_small", "gamma_s_wall.small"},
      {"gamma_s_wall_big", "gamma_s_wall.big"},
      {"mu_wall_small", "mu_wall.small"},
      {"mu_wall_big", "mu_wall.big"}};
  if (key.empty()) return "scene";
  if (key.starts_with("forces.")) {
    const std::string_view rest = key.substr(7);
    for (const auto& [from, to] : kForces)
      if (rest == from) return "scene.force." + std::string(to);
    return "scene.force." + std::string(rest);
  }
  if (key.starts_with("particles")) return "scene.fill." + std::string(key);
  return "scene." + std::string(key);
}

Scene scene_from_request(const v1::SubmitRunRequest& req, const std::filesystem::path& runs_dir) {
  Scene scene = default_scene();
  if (!req.scene_toml().empty()) {
    try {
      scene = parse_scene(req.scene_toml(), "scene_toml");
    } catch (const SceneError& e) {
      throw ServiceError(ErrorCode::kInvalidArgument, e.what());
    }
  }
  const bool structured = req.has_scene();
  if (structured) apply_scene_config(req.scene(), scene);

  auto invalid = [&](const std::string& key, const std::string& what) -> ServiceError {
    if (structured)
      return {ErrorCode::kInvalidArgument, rename_key(what, key, proto_field_of_scene_key(key))};
    return {ErrorCode::kInvalidArgument, "scene_toml: " + what};
  };
  try {
    validate_scene(scene);
  } catch (const SceneError& e) {
    throw invalid(e.key(), e.what());
  }
  // Profile widths: the scene checks allow up to 100000 slices or bins (a bin of 1e-300 once
  // crashed the daemon); every sample a client fetches carries both profiles, so this server
  // keeps them to 4096.
  if (scene.drum.length / scene.output.axial_bin > kMaxProfileBins)
    throw invalid("output.axial_bin",
                  "output.axial_bin = " + format_number(scene.output.axial_bin) +
                      ": allowed range [L / " + std::to_string(kMaxProfileBins) + ", L] (at most " +
                      std::to_string(kMaxProfileBins) + " axial slices on this server)");
  if (scene.drum.diameter / scene.output.radial_bin > kMaxProfileBins)
    throw invalid("output.radial_bin",
                  "output.radial_bin = " + format_number(scene.output.radial_bin) +
                      ": allowed range [D / " + std::to_string(kMaxProfileBins) +
                      ", D / 2] (at most " + std::to_string(kMaxProfileBins) +
                      " radial bins on this server)");
  // A file to start from must be an artifact of a run on this server.
  if (!scene.fill.from_file.empty()) {
    const std::string ref = scene.fill.from_file;
    const std::size_t slash = ref.find('/');
    const std::string run = ref.substr(0, slash);
    const std::string name = slash == std::string::npos ? std::string() : ref.substr(slash + 1);
    if (check_run_id(run) || check_artifact_name(name))
      throw invalid("fill.from_file",
                    "fill.from_file = \"" + ref +
                        "\": must be \"<run-id>/<artifact-name>\" of a run on this server");
    try {
      stat_artifact(runs_dir / run, name);
    } catch (const ServiceError&) {
      throw invalid("fill.from_file", "fill.from_file = \"" + ref + "\": no such artifact");
    }
    scene.fill.from_file = (runs_dir / run / name).string();
  }
  return scene;
}

}  // namespace grancyl::server
