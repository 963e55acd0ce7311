// Run time against error for the time step (issue "Engine speed", run time against error).
// For each dt: wall time per revolution of the quick-like scene, and the error of
//  (a) the head-on coefficient of restitution against the spring-dashpot closed form,
//  (b) the energy drift of an elastic gas,
//  (c) the dynamic angle of repose and S_r at the end of the run, against a reference run at
//      dt_ref, as mean and seed-to-seed spread over several seeds.
// Prints a table, writes accuracy.csv and accuracy.png (time per revolution vs error).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>

#include "grancyl/fill.hpp"
#include "grancyl/observables.hpp"
#include "grancyl/plot/figures.hpp"
#include "grancyl/simulation.hpp"
#include "sim_helpers.hpp"

using namespace grancyl;

namespace {

struct Dynamics {
  double angle_deg = 0, s_r = 0, seconds_per_rev = 0;
};

// |e - e_c| of a head-on collision, over kPhases impact phases relative to the step grid (the
// error of a single collision jumps with where the first touch falls between two steps).
struct RestitutionError {
  double mean = 0, max = 0;
};
constexpr int kPhases = 8;
RestitutionError restitution_error(double dt, double exact) {
  RestitutionError r;
  for (int k = 0; k < kPhases; ++k) {
    const double e = std::abs(testing::head_on(dt, 1.0, (k + 0.5) / kPhases).restitution - exact);
    r.mean += e / kPhases;
    r.max = std::max(r.max, e);
  }
  return r;
}

// Runs the scene for `revs` revolutions; the angle of repose is averaged over the last quarter.
Dynamics run_scene(Scene s, double revs) {
  Simulation sim(s);
  const std::int64_t steps_per_rev =
      std::llround(2 * std::numbers::pi / (std::abs(s.drum.omega) * s.dt));
  const std::int64_t total = std::llround(revs * static_cast<double>(steps_per_rev));
  const std::int64_t chunk = std::max<std::int64_t>(1, steps_per_rev / 8);
  double angle_sum = 0;
  int angle_n = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::int64_t done = 0; done < total; done += chunk) {
    sim.run(std::min(chunk, total - done));
    if (done >= 3 * total / 4) {
      const auto& p = sim.particles();
      const ConfigView v{p.x,           p.y,     p.z, p.diameter, p.species, s.drum.diameter,
                         s.drum.length, s.fill.b};
      const auto fit = fit_free_surface(v);
      if (fit.valid) {
        angle_sum += std::atan(fit.slope) * 180 / std::numbers::pi;
        ++angle_n;
      }
    }
  }
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& p = sim.particles();
  const ConfigView v{p.x,           p.y,     p.z, p.diameter, p.species, s.drum.diameter,
                     s.drum.length, s.fill.b};
  return {angle_n ? angle_sum / angle_n : NAN, radial_segregation(v), sec / revs};
}

struct Stats {
  double mean = 0, spread = 0;  // spread: sample standard deviation over seeds
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.spread += (x - s.mean) * (x - s.mean);
  s.spread = v.size() > 1 ? std::sqrt(s.spread / static_cast<double>(v.size() - 1)) : 0.0;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"grancyl accuracy benchmark: wall time per revolution against error, per dt"};
  std::vector<double> dts{0.01, 0.0075, 0.005, 0.0025, 0.00125};
  double dt_ref = 0.000625, revs = 20, D = 20, L = 24;
  std::int64_t n = 2600;
  int seeds = 3, threads = 0;
  std::string out = "accuracy";
  app.add_option("--dt", dts, "time steps to compare")->delimiter(',');
  app.add_option("--dt-ref", dt_ref, "reference time step");
  app.add_option("--revolutions", revs, "revolutions per dynamic run");
  app.add_option("--seeds", seeds, "seeds per time step");
  app.add_option("--diameter", D, "drum diameter");
  app.add_option("--length", L, "drum length");
  app.add_option("-n,--particles", n, "particles");
  app.add_option("--threads", threads, "threads (0: all)");
  app.add_option("--out", out, "output prefix (.csv, .png)");
  bool collisions_only = false;
  app.add_flag("--collisions-only", collisions_only,
               "only (a) and (b): restitution error over impact phases and energy drift, per dt");
  CLI11_PARSE(app, argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a long run shows (and keeps) its lines as it goes

  Scene base = default_scene();
  base.drum.diameter = D;
  base.drum.length = L;
  base.fill.n = n;
  base.threads = threads;
  const auto exact = spring_dashpot(1000, 5, 0.5);

  if (collisions_only) {
    std::printf("%8s %16s %16s %12s\n", "dt", "|e - e_c| mean", "|e - e_c| max", "dE/E");
    for (double dt : dts) {
      const auto r = restitution_error(dt, exact.restitution);
      std::printf("%8g %16.4g %16.4g %12.4g\n", dt, r.mean, r.max, testing::energy_error(dt, 3.0));
    }
    std::printf("(restitution over %d impact phases; closed form e_c = %.5f)\n", kPhases,
                exact.restitution);
    return 0;
  }

  auto dynamics = [&](double dt) {
    std::vector<double> angle, sr, spr;
    for (int k = 0; k < seeds; ++k) {
      Scene s = base;
      s.dt = dt;
      s.fill.seed = static_cast<std::uint64_t>(k + 1);
      const auto d = run_scene(s, revs);
      angle.push_back(d.angle_deg);
      sr.push_back(d.s_r);
      spr.push_back(d.seconds_per_rev);
    }
    return std::array<Stats, 3>{stats(angle), stats(sr), stats(spr)};
  };
  std::printf("reference: dt = %g, %d seeds, %g revolutions, N = %lld, D = %g, L = %g\n", dt_ref,
              seeds, revs, static_cast<long long>(n), D, L);
  const auto ref = dynamics(dt_ref);
  std::printf("reference angle of repose %.2f +- %.2f deg, S_r %.4f +- %.4f\n", ref[0].mean,
              ref[0].spread, ref[1].mean, ref[1].spread);
  std::ofstream csv(out + ".csv");
  csv << "dt,s_per_rev,restitution_error,restitution_error_max,energy_drift,angle_deg,angle_spread,"
         "angle_error,s_r,"
         "s_r_spread,s_r_error\n";
  std::printf("%8s %10s %12s %12s %16s %10s %16s %10s\n", "dt", "s/rev", "|e - e_c|*", "dE/E",
              "angle (deg)", "|d angle|", "S_r", "|d S_r|");
  std::vector<double> xs, e_rest, e_energy, e_angle, e_sr;
  double best_dt = 0;
  for (double dt : dts) {
    const auto rest = restitution_error(dt, exact.restitution);
    const double rest_err = rest.mean;
    const double drift = testing::energy_error(dt, 3.0);
    const auto d = dynamics(dt);
    const double da = std::abs(d[0].mean - ref[0].mean), ds = std::abs(d[1].mean - ref[1].mean);
    std::printf("%8g %10.3f %12.4g %12.4g %9.2f +- %4.2f %10.2f %9.4f +- %5.4f %10.4f\n", dt,
                d[2].mean, rest_err, drift, d[0].mean, d[0].spread, da, d[1].mean, d[1].spread, ds);
    csv << dt << ',' << d[2].mean << ',' << rest_err << ',' << rest.max << ',' << drift << ','
        << d[0].mean << ',' << d[0].spread << ',' << da << ',' << d[1].mean << ',' << d[1].spread
        << ',' << ds << std::endl;  // flushed per row
    // Within the seed-to-seed spread of the reference and of this dt combined.
    const double tol_a = std::hypot(ref[0].spread, d[0].spread);
    const double tol_s = std::hypot(ref[1].spread, d[1].spread);
    if (da <= tol_a && ds <= tol_s && dt > best_dt) best_dt = dt;
    xs.push_back(d[2].mean);
    e_rest.push_back(rest_err);
    e_energy.push_back(drift);
    e_angle.push_back(da / std::max(1e-9, std::abs(ref[0].mean)));
    e_sr.push_back(ds);
  }
  std::printf("* restitution error: mean over %d impact phases relative to the step grid\n",
              kPhases);
  if (best_dt > 0)
    std::printf("fastest dt whose angle and S_r errors stay within the seed-to-seed spread: %g\n",
                best_dt);
  else
    std::printf("no dt stayed within the seed-to-seed spread\n");
  plot::SeriesOptions opt;
  opt.title = "error against wall time per revolution";
  opt.xlabel = "seconds per revolution";
  opt.ylabel = "log10 error";
  opt.include_zero = false;
  auto lg = [](std::vector<double> v) {
    for (auto& x : v) x = x > 0 ? std::log10(x) : NAN;
    return v;
  };
  plot::write_series_png(out + ".png", xs, {lg(e_rest), lg(e_energy), lg(e_angle), lg(e_sr)},
                         {"restitution", "energy drift", "angle (rel.)", "S_r"}, opt);
  std::printf("wrote %s.csv and %s.png\n", out.c_str(), out.c_str());
  return 0;
}
