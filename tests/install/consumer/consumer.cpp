#include <cstdio>

#include "grancyl/observables.hpp"
#include "grancyl/simulation.hpp"

int main() {
  grancyl::Scene s = grancyl::default_scene();
  s.drum.diameter = 10;
  s.drum.length = 8;
  s.fill.n = 100;
  grancyl::Simulation sim(s);
  sim.run(50);
  std::printf("consumer: %zu particles, step %lld\n", sim.particles().size(),
              static_cast<long long>(sim.step_count()));
  return sim.step_count() == 50 ? 0 : 1;
}
