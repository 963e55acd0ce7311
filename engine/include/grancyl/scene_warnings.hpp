// Settings that validate but are likely to fail or to leave the paper's regime: a time step
// that under-resolves collisions, a Froude number past the paper's, a k_n too soft for the
// load it carries. `grancyl validate`, `grancyl run` and grancyld report them; a blow-up
// names the ones that could have caused it.
#pragma once

#include <string>
#include <vector>

#include "grancyl/fill.hpp"
#include "grancyl/scene.hpp"

namespace grancyl {

// A contact overlapping by more than this fraction of its contact diameter has passed through
// its partner: the integration is no longer meaningful and the run aborts (a blow-up).
inline constexpr double kBlowUpOverlap = 0.5;
// Static compression (DerivedQuantities) above which k_n is reported as too soft: half the
// blow-up bound, since flowing grains press harder than resting ones.
inline constexpr double kSoftCompression = 0.25;
// omega_t dt (DerivedQuantities::tangential_omega_dt) above which the tangential spring is
// reported as under-resolved: about 6 steps per half period, the defaults' 0.33 giving 9.4.
inline constexpr double kTangentialOmegaDt = 0.5;
// gamma_n dt / m_eff (DerivedQuantities::damping_dt) above which the normal damping is reported
// as under-resolved: half its instability limit of 2 (measured: gamma_n 150 runs, 170 blows up
// at the lightest pair's m_eff 0.39 and dt 0.005, a limit of 1.9-2.2).
inline constexpr double kDampingDt = 1.0;

struct SceneWarning {
  std::string field;  // the setting to change, as in a scene file ("dt", "forces.k_n")
  std::string text;
  // Whether the setting can make a run blow up (a blow-up's message names those): not so for
  // the regime (Froude number, no gravity), a fill of one species or an unused setting.
  bool can_blow_up = true;
  std::string line() const { return field + ": " + text; }  // as printed and logged
};

std::vector<SceneWarning> scene_warnings(const Scene& scene, const DerivedQuantities& q);

// For a blow-up message: the warnings that bear on it (time step, stiffness), or a general
// hint when none applies.
std::string blow_up_hint(const Scene& scene);

}  // namespace grancyl
