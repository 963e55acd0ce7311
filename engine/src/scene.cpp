#include "grancyl/scene.hpp"

#include <algorithm>

namespace grancyl {

void ForceParams::set_mu_from_gamma(double mu_max) {
  // Paper: mu^{cc'} / mu^{dd'} = gamma_s^{cc'} / gamma_s^{dd'}, the largest mu equal to 0.5.
  double gmax = 0.0;
  for (const auto& row : gamma_s)
    for (double g : row) gmax = std::max(gmax, g);
  for (int a = 0; a < kNumSpecies; ++a)
    for (int c = 0; c < kNumSpecies; ++c)
      mu[a][c] = gmax > 0.0 ? mu_max * gamma_s[a][c] / gmax : mu_max;
}

Scene default_scene() {
  Scene s;
  s.force.set_mu_from_gamma(0.5);
  for (int c = 0; c < kNumSpecies; ++c) {
    s.force.gamma_s_wall[c] = s.force.gamma_s[c][c];
    s.force.mu_wall[c] = s.force.mu[c][c];
  }
  s.fill.n = 18800;  // Table I run E
  return s;
}

}  // namespace grancyl
