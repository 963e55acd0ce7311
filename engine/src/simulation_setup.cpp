// Simulation::Impl's setup: contact coefficients per species pair, the kernel for the scene's
// features, where the kernel's per-grain records are packed, the particles placed.
#include <omp.h>

#include <cstdlib>

#include "simulation_impl.hpp"

namespace grancyl {

void Simulation::Impl::configure(const Scene& s) {
  scene = s;
  R = 0.5 * s.drum.diameter;
  L = s.drum.length;
  dt = s.dt;
  g = s.gravity;
  omega = s.drum.omega;
  grain_wall = s.drum.wall == WallKind::kGrains;
  if (grain_wall)
    lattice = detail::WallLattice::make(R, L, s.drum.wall_grain_diameter, s.drum.periodic);
  threads = s.threads > 0 ? s.threads : omp_get_max_threads();
  const auto& f = s.force;
  const double gamma_n = f.normal_damping ? f.gamma_n : 0.0;
  const bool spring = f.tangential_spring && f.k_g > 0.0;
  for (int a = 0; a < 2; ++a) {
    for (int c = 0; c < 2; ++c) {
      auto& k = pair_coef[a][c];
      k.k_n = f.k_n;
      k.gamma_n = gamma_n;
      k.gamma_s = f.sliding_friction ? f.gamma_s[a][c] : 0.0;
      k.mu = f.mu[a][c];
      k.k_g = spring ? f.k_g : 0.0;
      k.u_reset = f.u_reset;
    }
    auto& w = wall_coef[a];
    w.k_n = f.k_n;
    w.gamma_n = gamma_n;
    w.gamma_s = (f.sliding_friction && f.wall_friction) ? f.gamma_s_wall[a] : 0.0;
    w.mu = f.wall_friction ? f.mu_wall[a] : 0.0;
    // The wall's spring is its own setting: k_g_wall > 0 works even when k_g = 0.
    w.k_g = (f.tangential_spring && f.wall_friction && f.k_g_wall > 0) ? f.k_g_wall : 0.0;
    w.u_reset = f.u_reset;
  }
  cap_k_n = f.k_n;
  cap_gamma_n = gamma_n;
  features.friction = f.sliding_friction;
  features.history = spring;
  wall_history = wall_coef[0].k_g > 0 || wall_coef[1].k_g > 0;
  lattice_history = grain_wall && wall_history;
  const auto& gs = f.gamma_s;
  const auto& mu = f.mu;
  features.table = !(gs[0][0] == gs[0][1] && gs[0][0] == gs[1][1] && mu[0][0] == mu[0][1] &&
                     mu[0][0] == mu[1][1]);
  features.periodic = s.drum.periodic;
  pair_kernel =
      detail::select_pair_kernel((features.friction ? 8 : 0) | (features.history ? 4 : 0) |
                                 (features.table ? 2 : 0) | (features.periodic ? 1 : 0));
}

void Simulation::Impl::choose_packing() {
  // Beyond the caches (some 1 KiB per grain), packing the records during the first half kick
  // saves a sweep through memory (3 % at 250k grains); below, the separate pass is a little
  // faster (1-2 % on run E). Same bits either way; GRANCYL_PACK_WHILE_KICKING=0/1 overrides.
  constexpr std::size_t kPackWhileKicking = 100000;
  const char* env = std::getenv("GRANCYL_PACK_WHILE_KICKING");
  pack_while_kicking = env && *env ? env[0] == '1' : p.size() >= kPackWhileKicking;
}

void Simulation::Impl::set_particles(std::vector<ParticleSpec> specs) {
  p = Particles{};
  for (std::size_t k = 0; k < specs.size(); ++k)
    p.push_back(specs[k], static_cast<std::uint32_t>(k));
}

}  // namespace grancyl
