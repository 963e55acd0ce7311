// Throughput of the engine on a settled, turning drum (default: Table I run E).
// Prints ns per particle-step for each thread count, neighbours and contacts per particle and
// bytes per particle, so the scene can be compared with LAMMPS's (bench/compare_lammps.sh).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>

#include "grancyl/fill.hpp"
#include "grancyl/simulation.hpp"

using namespace grancyl;

int main(int argc, char** argv) {
  CLI::App app{"grancyl engine benchmark: a settled, turning drum (Table I run E by default)"};
  double D = 30, L = 120;
  std::int64_t n = 18800, settle = 6000, steps = 2000;
  std::vector<int> threads{1, 2};
  double skin = 0.4, k_g = 500;
  bool periodic = false, uniform_gamma = false;
  app.add_option("--diameter", D, "drum diameter D");
  app.add_option("--length", L, "drum length L");
  app.add_option("-n,--particles", n, "particle count N");
  app.add_option("--settle", settle, "steps before timing (settling and spin-up)");
  app.add_option("--steps", steps, "timed steps");
  app.add_option("--threads", threads, "thread counts to time")->delimiter(',');
  app.add_option("--skin", skin, "Verlet skin");
  app.add_option("--k-g", k_g, "tangential spring k_g (0 disables the contact history)");
  app.add_flag("--periodic", periodic, "axially periodic drum (no end caps)");
  app.add_flag("--uniform-gamma", uniform_gamma, "all gamma_s = 10 (no species table)");
  CLI11_PARSE(app, argc, argv);

  Scene s = default_scene();
  s.drum.diameter = D;
  s.drum.length = L;
  s.drum.periodic = periodic;
  s.fill.n = n;
  s.neighbour.skin = skin;
  s.force.k_g = k_g;
  s.force.k_g_wall = k_g;
  if (uniform_gamma) {
    for (auto& row : s.force.gamma_s) row = {10.0, 10.0};
    s.force.set_mu_from_gamma(0.5);
    s.force.gamma_s_wall = {10.0, 10.0};
    s.force.mu_wall = {0.5, 0.5};
  }
  s.threads = threads.empty() ? 0 : threads.back();
  std::printf("scene: N = %lld, D = %g, L = %g, rho = %.3f, skin = %g, k_g = %g%s%s\n",
              static_cast<long long>(n), D, L, fill_density(s, n), skin, k_g,
              periodic ? ", periodic" : "", uniform_gamma ? ", uniform gamma_s" : "");
  const auto t0 = std::chrono::steady_clock::now();
  Simulation settled(s);
  settled.run(settle);
  const double t_settle = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("settled %lld steps (%.2f revolutions) in %.1f s\n", static_cast<long long>(settle),
              settled.revolutions(), t_settle);
  const SimulationState state = settled.save_state();
  for (int t : threads) {
    Scene st = s;
    st.threads = t;
    Simulation sim(st, state);
    const auto rebuilds0 = sim.neighbour_stats().rebuilds;
    const auto a = std::chrono::steady_clock::now();
    sim.run(steps);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
    const auto ns = sim.neighbour_stats();
    const double pstep = static_cast<double>(n) * static_cast<double>(steps);
    std::printf("threads %d: %.1f ns/particle-step (wall), %.2f M particle-steps/s, "
                "%.2f neighbours/particle (half list), %.2f contacts/particle, rebuild every "
                "%.1f steps, %.0f bytes/particle\n",
                t, sec * 1e9 / pstep, pstep / sec / 1e6, ns.neighbours_per_particle,
                ns.contacts_per_particle,
                static_cast<double>(steps) / std::max<std::int64_t>(1, ns.rebuilds - rebuilds0),
                static_cast<double>(ns.bytes) / static_cast<double>(n));
  }
  return 0;
}
