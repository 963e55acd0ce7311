// Numerical stability suite (issue "Engine speed", numerical stability):
//  1. largest stable dt for k_n = 1000, 2000, 1e4, 1e5 (bisection), against the collision time;
//  2. stiff contacts (k_n = 1e5) at the matching dt;
//  3. grains started overlapping;
//  4. a very fast drum (Froude number near 1);
//  5. a long run of the quick scene (--long-steps, default 1e6) with bounded kinetic energy and
//     no grain escaping.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "grancyl/fill.hpp"
#include "grancyl/simulation.hpp"

using namespace grancyl;

namespace {

Scene small_drum(double k_n, double dt) {
  Scene s = default_scene();
  s.drum.diameter = 14;
  s.drum.length = 8;
  s.fill.n = 300;
  s.fill.initial_speed = 1.0;  // livelier than the default: collisions at speed
  s.force.k_n = k_n;
  s.dt = dt;
  s.threads = 1;
  return s;
}

struct Outcome {
  bool stable;
  std::string why;
  double ke_max;
};

// Stable: no blow-up, no escape, kinetic energy per grain stays below ke_limit.
Outcome try_run(const Scene& s, double time_units, double ke_limit = 50.0) {
  try {
    Simulation sim(s);
    const auto steps = static_cast<std::int64_t>(time_units / s.dt);
    double ke_max = 0;
    for (std::int64_t k = 0; k < steps; k += 50) {
      sim.run(std::min<std::int64_t>(50, steps - k));
      const double ke = sim.kinetic_energy() / static_cast<double>(sim.particles().size());
      ke_max = std::max(ke_max, ke);
      if (!(ke < ke_limit))
        return {false, "kinetic energy per grain " + std::to_string(ke), ke_max};
    }
    return {true, "", ke_max};
  } catch (const SimulationError& e) {
    return {false, e.what(), 0};
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"grancyl stability suite"};
  std::int64_t long_steps = 1000000;
  int threads = 0;
  app.add_option("--long-steps", long_steps, "steps of the long quick-scene run (0: skip)");
  app.add_option("--threads", threads, "threads for the long run (0: all)");
  CLI11_PARSE(app, argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress shows line by line even into a file

  std::printf("1. largest stable dt (300 grains, D = 14, lively start, 400 collision times)\n");
  std::printf("%10s %12s %12s %14s %12s\n", "k_n", "t_c", "dt_max", "t_c / dt_max", "0.1 t_c");
  for (double k_n : {1000.0, 2000.0, 1e4, 1e5}) {
    const double t_c = spring_dashpot(k_n, 5, 0.5 * std::pow(kSmallDiameter - 0.2, 3)).duration;
    double lo = t_c / 50, hi = t_c;  // lo assumed stable, hi unstable
    const double span = 400 * t_c;
    if (!try_run(small_drum(k_n, lo), span).stable) {
      std::printf("%10g: unstable even at dt = %g\n", k_n, lo);
      continue;
    }
    for (int it = 0; it < 8; ++it) {
      const double mid = std::sqrt(lo * hi);
      (try_run(small_drum(k_n, mid), span).stable ? lo : hi) = mid;
    }
    std::printf("%10g %12.5f %12.5f %14.1f %12.5f\n", k_n, t_c, lo, t_c / lo, 0.1 * t_c);
  }

  std::printf("\n2. past the limit: dt = 0.05 at k_n = 1000 must stop with a clear error\n");
  {
    const auto r = try_run(small_drum(1000, 0.05), 40);
    std::printf("   %s: %s\n", r.stable ? "NOT DETECTED" : "stopped", r.why.c_str());
  }

  std::printf(
      "\n3. stiff contacts: k_n = 1e5 at dt = 0.0005 (t_c / dt about 14, as the default)\n");
  {
    const auto r = try_run(small_drum(1e5, 0.0005), 10);
    std::printf("   %s, max KE/grain %.3f %s\n", r.stable ? "stable" : "UNSTABLE", r.ke_max,
                r.why.c_str());
  }

  std::printf("\n4. grains started overlapping by 20%% of their diameter\n");
  {
    Scene s = small_drum(1000, 0.005);
    s.fill.n.reset();
    s.fill.initial = InitialState::kParticleList;
    for (int i = 0; i < 8; ++i)
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 6; ++k) {
          ParticleSpec p;
          p.r = {-3.2 + 0.8 * i, -5.0 + 0.8 * j, 1.5 + 0.8 * k};
          p.diameter = 1.0;
          s.fill.particles.push_back(p);
        }
    const auto r = try_run(s, 20);
    std::printf("   %zu grains: %s, max KE/grain %.3f %s\n", s.fill.particles.size(),
                r.stable ? "relaxed without blow-up" : "UNSTABLE", r.ke_max, r.why.c_str());
  }

  std::printf("\n5. very fast drum: Froude number 1 (Omega = sqrt(2 g / D))\n");
  {
    Scene s = small_drum(1000, 0.005);
    s.fill.initial_speed = 0.1;
    s.drum.omega = std::sqrt(2 * s.gravity / s.drum.diameter);
    const auto r = try_run(s, 60);
    std::printf("   Omega = %.3f: %s, max KE/grain %.3f %s\n", s.drum.omega,
                r.stable ? "stable, no escape" : "UNSTABLE", r.ke_max, r.why.c_str());
  }

  if (long_steps > 0) {
    std::printf("\n6. %lld steps of the quick scene (D = 20, L = 24, N = 2600)\n",
                static_cast<long long>(long_steps));
    Scene s = default_scene();
    s.drum.diameter = 20;
    s.drum.length = 24;
    s.fill.n = 2600;
    s.threads = threads;
    Simulation sim(s);
    double ke_max = 0;
    const auto t0 = std::chrono::steady_clock::now();
    bool ok = true;
    try {
      for (std::int64_t k = 0; k < long_steps; k += 5000) {
        sim.run(std::min<std::int64_t>(5000, long_steps - k));
        ke_max = std::max(ke_max, sim.kinetic_energy() / 2600.0);
      }
      const auto& p = sim.particles();
      for (std::size_t i = 0; i < p.size(); ++i)
        if (std::hypot(p.x[i], p.y[i]) >= 10.0 || p.z[i] < 0 || p.z[i] > 24) ok = false;
    } catch (const SimulationError& e) {
      ok = false;
      std::printf("   %s\n", e.what());
    }
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("   %s after %.1f revolutions in %.0f s: max KE/grain %.3f\n",
                ok ? "all grains inside" : "FAILED", sim.revolutions(), sec, ke_max);
  }
  return 0;
}
