#include "grancyl/scene_warnings.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

#include "grancyl/particles.hpp"

namespace grancyl {

namespace {

template <class... A>
std::string format(const char* f, A... a) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, a...);
  return buf;
}

// A particle list or a file fixes the grains themselves: the lattice fill's own settings
// then do nothing, which a changed value suggests the user did not expect.
void unused_fill_settings(const FillParams& f, std::vector<SceneWarning>& out) {
  const char* source = f.initial == InitialState::kParticleList ? "the [[particles]] list"
                       : f.initial == InitialState::kFromFile   ? "fill.from_file"
                                                                : nullptr;
  if (source == nullptr) return;
  const FillParams defaults;
  auto unused = [&](const char* field, const char* what) {
    out.push_back({field, format("not used: %s gives the grains' %s", source, what), false});
  };
  if (f.seed != defaults.seed) unused("fill.seed", "positions and velocities");
  if (f.initial_speed != defaults.initial_speed) unused("fill.initial_speed", "velocities");
  if (f.blocks != defaults.blocks) unused("fill.blocks", "positions and species");
  if (f.big_fraction) unused("fill.big_fraction", "species");
}

}  // namespace

std::vector<SceneWarning> scene_warnings(const Scene& scene, const DerivedQuantities& q) {
  std::vector<SceneWarning> out;
  const double k_n = scene.force.k_n;
  if (q.dt_over_collision_time > 0.1)
    out.push_back({"dt", format("dt = %g is more than t_c / 10 = %.4g for k_n = %g: collisions are "
                                "resolved by fewer than 10 steps; expect inaccurate restitution "
                                "or blow-up",
                                scene.dt, q.collision_time / 10, k_n)});
  if (q.tangential_omega_dt > kTangentialOmegaDt) {
    const bool wall = scene.force.wall_friction && 0.5 * scene.force.k_g_wall > scene.force.k_g;
    out.push_back(
        {wall ? "forces.k_g_wall" : "forces.k_g",
         format("%s = %g with dt = %g: a stuck contact's tangential spring oscillates at "
                "omega_t dt = %.2f for the lightest grains (d = %.3g): %.1f steps per half period, "
                "where the defaults give 9.4 and this warns below 6.3 (leapfrog is unstable at "
                "omega_t dt = 2); lower dt or the spring",
                wall ? "k_g_wall" : "k_g", wall ? scene.force.k_g_wall : scene.force.k_g, scene.dt,
                q.tangential_omega_dt, q.smallest_diameter,
                std::numbers::pi / q.tangential_omega_dt)});
  }
  if (q.damping_dt > kDampingDt)
    out.push_back(
        {"forces.gamma_n",
         format("gamma_n = %g with dt = %g: the lightest pair's damping step gamma_n dt / m_eff "
                "= %.2f, where leapfrog's explicit damping is unstable at 2 (and the collision "
                "time, infinite past critical damping at gamma_n = %.3g, cannot show it); lower "
                "dt or gamma_n",
                scene.force.gamma_n, scene.dt, q.damping_dt,
                2 * std::sqrt(k_n * 0.5 * mass_of_diameter(q.smallest_diameter)))});
  if (std::isinf(q.froude))
    out.push_back({"gravity",
                   "gravity = 0 with the drum turning: nothing pulls the bed down the "
                   "slope, so it does not cascade and the paper's segregation cannot "
                   "form (Froude number infinite)",
                   false});
  else if (q.froude > 0.2)
    out.push_back({"drum.omega",
                   format("Froude number %.3f > 0.2: outside the paper's regime "
                          "(centrifuging)",
                          q.froude),
                   false});
  if (q.base_compression > kSoftCompression)
    out.push_back({"forces.k_n",
                   format("k_n = %g is soft for this bed: its base is compressed by about %.0f%% "
                          "of a grain's diameter (h g / k_n, bed depth h = %.1f, the paper's "
                          "column estimate) and a contact deeper than %.0f%% aborts the run; raise "
                          "forces.k_n (lowering dt with it)",
                          k_n, 100 * q.base_compression, q.bed_depth, 100 * kBlowUpOverlap)});
  if (q.weight_compression > kSoftCompression)
    out.push_back({"forces.k_n",
                   format("k_n = %g is soft for the heavier grains (b = %g): one's weight on a "
                          "single contact compresses it by %.0f%% of the smaller diameter "
                          "(m g / k_n) and a contact deeper than %.0f%% aborts the run; raise "
                          "forces.k_n (lowering dt with it) or bring fill.b closer to 1",
                          k_n, scene.fill.b, 100 * q.weight_compression, 100 * kBlowUpOverlap)});
  if (q.n > 0 && (q.n_big == 0 || q.n_small == 0)) {
    // S_a (Eq. 6) and S_r (Eq. 7) compare the two species: with one alone they read 0.
    const bool list = scene.fill.initial == InitialState::kParticleList ||
                      scene.fill.initial == InitialState::kFromFile;
    const char* field = scene.fill.initial == InitialState::kFromFile ? "fill.from_file"
                        : list                                        ? "particles"
                        : scene.fill.big_fraction                     ? "fill.big_fraction"
                                                                      : "fill.n";
    out.push_back(
        {field,
         format("the fill has no %s grains (%lld of N = %lld are big%s): S_a and S_r "
                "compare the two species, so they read 0 throughout and no bands can form",
                q.n_big == 0 ? "big" : "small", static_cast<long long>(q.n_big),
                static_cast<long long>(q.n),
                list ? "" : format(", big fraction %.4g", q.big_fraction).c_str()),
         false});
  }
  unused_fill_settings(scene.fill, out);
  return out;
}

std::string blow_up_hint(const Scene& scene) {
  std::string hint;
  for (const auto& w : scene_warnings(scene, derive(scene)))
    if (w.can_blow_up) hint += (hint.empty() ? "" : "; ") + w.line();
  if (!hint.empty()) return hint;
  return format(
      "dt = %g may be too large for k_n = %g, or grains met too fast (see `grancyl "
      "validate`)",
      scene.dt, scene.force.k_n);
}

}  // namespace grancyl
