// Throughput of the engine on a settled, turning drum (default: Table I run E).
// Prints ns per particle-step for each thread count, neighbours and contacts per particle and
// bytes per particle, so the scene can be compared with LAMMPS's (bench/compare_lammps.sh).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <ctime>

#include "grancyl/fill.hpp"
#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/engine_frame.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/observables.hpp"
#include "grancyl/scene_file.hpp"
#include "grancyl/simulation.hpp"

using namespace grancyl;

int main(int argc, char** argv) {
  CLI::App app{"grancyl engine benchmark: a settled, turning drum (Table I run E by default)"};
  double D = 30, L = 120;
  std::int64_t n = 18800, settle = 6000, steps = 2000;
  std::vector<int> threads{1, 2};
  double skin = 0.4, k_g = 500;
  bool periodic = false, uniform_gamma = false;
  std::string state_file;
  bool features = false;
  std::string wall = "image";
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
  app.add_option(
         "--wall", wall,
         "curved wall: image (a smooth rough cylinder) or grains (a lattice of fixed grains)")
      ->check(CLI::IsMember({"image", "grains"}));
  app.add_option("--state", state_file,
                 "settled state: read it if it exists (same scene), else settle and write it");
  app.add_flag("--features", features,
               "also time the specialised kernels: k_g = 0 (no history), one gamma_s (no species "
               "table), periodic (no end caps), from the same state");
  CLI11_PARSE(app, argc, argv);

  Scene s = default_scene();
  s.drum.diameter = D;
  s.drum.length = L;
  s.drum.periodic = periodic;
  s.drum.wall = wall == "grains" ? WallKind::kGrains : WallKind::kImage;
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
  std::printf("scene: N = %lld, D = %g, L = %g, rho = %.3f, skin = %g, k_g = %g%s%s%s\n",
              static_cast<long long>(n), D, L, fill_density(s, n), skin, k_g,
              periodic ? ", periodic" : "", uniform_gamma ? ", uniform gamma_s" : "",
              wall == "grains" ? ", lattice wall" : "");
  // The bed is settled against the image wall whichever wall is timed, so one state file
  // serves both and the two walls start from the same grains.
  Scene settle_scene = s;
  settle_scene.drum.wall = WallKind::kImage;
  SimulationState state;
  if (!state_file.empty() && std::filesystem::exists(state_file)) {
    state = io::read_checkpoint(state_file, settle_scene);
    std::printf("settled state read from %s (step %lld)\n", state_file.c_str(),
                static_cast<long long>(state.step));
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    Simulation settled(settle_scene);
    settled.run(settle);
    const double t_settle =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("settled %lld steps (%.2f revolutions) in %.1f s\n", static_cast<long long>(settle),
                settled.revolutions(), t_settle);
    state = settled.save_state();
    if (!state_file.empty())
      io::write_checkpoint(state_file, state, settle_scene, scene_to_toml(settle_scene));
  }
  double last_ns = 0;  // wall ns per particle-step of the last timed thread count
  for (int t : threads) {
    Scene st = s;
    st.threads = t;
    Simulation sim(st, state);
    const auto rebuilds0 = sim.neighbour_stats().rebuilds;
    const auto a = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    sim.run(steps);
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
    const auto ns = sim.neighbour_stats();
    const double pstep = static_cast<double>(n) * static_cast<double>(steps);
    last_ns = sec * 1e9 / pstep;
    std::printf(
        "threads %d: %.1f ns/particle-step (wall), %.2f M particle-steps/s, "
        "%.2f neighbours/particle (half list), %.2f contacts/particle, rebuild every "
        "%.1f steps, %.0f bytes/particle; CPU %.1f ns/particle-step (all threads: a loaded "
        "machine inflates wall time, not this)\n",
        t, sec * 1e9 / pstep, pstep / sec / 1e6, ns.neighbours_per_particle,
        ns.contacts_per_particle,
        static_cast<double>(steps) / std::max<std::int64_t>(1, ns.rebuilds - rebuilds0),
        static_cast<double>(ns.bytes) / static_cast<double>(n), cpu * 1e9 / pstep);
  }
  {
    // What one sample costs (observables + the frame copy a snapshot stream reads), against
    // the steps between samples at the default interval (0.5 revolutions).
    const Particles& p = state.particles;
    const ConfigView v{p.x, p.y, p.z, p.diameter, p.species, D, L, s.fill.b};
    const auto a = std::chrono::steady_clock::now();
    const int reps = 20;
    double sink = 0;
    for (int r = 0; r < reps; ++r) {
      sink += axial_segregation(v) + radial_segregation(v);
      sink += axial_profile(v).size() + radial_profile(v).size();
      sink += count_bands(axial_profile(v));
      sink += io::make_frame(p, 0, 0, 0).x.size();
    }
    const double per_sample =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count() / reps;
    const double steps_per_sample = 0.5 * 2 * 3.141592653589793 / (s.drum.omega * s.dt);
    std::printf(
        "one sample (S_a, S_r, profiles, bands, frame copy): %.2f ms; at one sample per "
        "0.5 revolutions (%.0f steps) that is %.3f%% of the step time at %.0f ns/particle-step%s\n",
        per_sample * 1e3, steps_per_sample,
        100 * per_sample / (steps_per_sample * static_cast<double>(n) * last_ns * 1e-9), last_ns,
        sink < 0 ? "!" : "");
  }
  if (features) {
    // Same positions and velocities, different scenes: each variant's kernel skips one part.
    auto time_variant = [&](const char* label, const Scene& v) {
      Simulation sim(v, state);
      sim.run(std::max<std::int64_t>(1, steps / 10));  // let the list settle for this scene
      const auto a = std::chrono::steady_clock::now();
      sim.run(steps);
      const double sec =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
      const double ns = sec * 1e9 / (static_cast<double>(n) * static_cast<double>(steps));
      std::printf("feature %-34s %7.1f ns/particle-step\n", label, ns);
      return ns;
    };
    Scene base = s;
    base.threads = threads.empty() ? 1 : threads.front();
    base.drum.wall = WallKind::kImage;  // the variants below are measured against the image wall
    const double t0 = time_variant("baseline (all terms, capped drum)", base);
    Scene no_hist = base;
    no_hist.force.k_g = 0;
    no_hist.force.k_g_wall = 0;
    const double t1 = time_variant("k_g = 0: no contact history", no_hist);
    Scene uniform = base;
    for (auto& row : uniform.force.gamma_s) row = {10.0, 10.0};
    uniform.force.set_mu_from_gamma(0.5);
    const double t2 = time_variant("all gamma_s equal: no species table", uniform);
    Scene periodic_scene = base;
    periodic_scene.drum.periodic = true;
    const double t3 = time_variant("periodic: no end caps", periodic_scene);
    std::printf("savings vs baseline: history %.1f%%, species table %.1f%%, end caps %.1f%%\n",
                100 * (t0 - t1) / t0, 100 * (t0 - t2) / t0, 100 * (t0 - t3) / t0);
    // The other way: what the lattice wall (drum.wall = "grains") adds to the image wall.
    Scene lattice = base;
    lattice.drum.wall = WallKind::kGrains;
    const double t4 = time_variant("lattice wall (drum.wall = grains)", lattice);
    std::printf("cost of the lattice wall vs the image wall: %+.1f%%\n", 100 * (t4 - t0) / t0);
  }
  return 0;
}
