// grancyl: run, check and analyse scenes on one machine, no server needed.
//   grancyl run scene.toml [--revolutions N] [--out DIR] [--threads T]
//   grancyl validate scene.toml [--particle-mm MM]
//   grancyl analyze FILE [--profiles axial|radial] [--axial-bin W] [--radial-bin W]
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <numbers>
#include <optional>
#include <sstream>

#include "grancyl/fill.hpp"
#include "grancyl/io/analyze.hpp"
#include "grancyl/run/initial_file.hpp"
#include "grancyl/run/output_sizes.hpp"
#include "grancyl/run/run_driver.hpp"
#include "grancyl/scene_file.hpp"
#include "grancyl/scene_warnings.hpp"
#include "grancyl/simulation.hpp"
#include "run_log.hpp"
#include "stop_signals.hpp"

using namespace grancyl;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string_view outcome_name(RunOutcome outcome) {
  switch (outcome) {
    case RunOutcome::kFinished:
      return "finished";
    case RunOutcome::kPaused:
      return "paused";
    case RunOutcome::kCancelled:
      return "cancelled";
    case RunOutcome::kFailed:
      return "failed";
  }
  return "stopped";
}

std::string eta_text(double seconds) {
  if (!(seconds >= 0) || seconds > 1e8) return "--";
  const long s = static_cast<long>(seconds);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  return buf;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  return std::string((std::istreambuf_iterator<char>(f)), {});
}

// A canonical scene text an earlier grancyl wrote (it names fewer defaults): the same scene,
// and no comment of the user's (every comment line is one the canonical text has).
bool is_older_canonical_text(const std::string& text, const Scene& scene) {
  const std::string now = scene_to_toml(scene);
  try {
    if (scene_to_toml(parse_scene(text, "scene.toml")) != now) return false;
  } catch (const std::exception&) {
    return false;
  }
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    if (line.starts_with("#") && now.find(line + "\n") == std::string::npos) return false;
  return true;
}

// The run writes its canonical scene to OUT/scene.toml. If that is the very file given, keep
// the user's own text (comments and all) beside it as scene.toml.orig (.orig.2, ... for each
// text not kept yet) rather than lose it.
void keep_users_scene_text(const std::string& file, const std::string& out, const Scene& scene) {
  std::error_code ec;
  const std::filesystem::path stored = std::filesystem::path(out) / "scene.toml";
  if (!std::filesystem::equivalent(file, stored, ec)) return;
  const std::string text = slurp(file);
  std::filesystem::path keep = stored.string() + ".orig";
  bool kept = text == scene_to_toml(scene) || is_older_canonical_text(text, scene);
  for (int k = 2; !kept && std::filesystem::exists(keep, ec); ++k) {
    kept = slurp(keep) == text;
    if (!kept) keep = stored.string() + ".orig." + std::to_string(k);
  }
  if (!kept && std::filesystem::copy_file(file, keep, ec))
    std::printf(
        "# %s is the run's own scene file, rewritten in canonical form; yours is kept as %s\n",
        stored.string().c_str(), keep.string().c_str());
}

// A fill.from_file that cannot be loaded, reported as a scene error (exit 2): the key, what is
// wrong with the file, and the scene file's line, as for the errors found when it is read.
int report_from_file_error(const std::string& scene_file, const std::exception& e) {
  const std::string key = "fill.from_file";
  std::string what = e.what();
  if (what.rfind(key, 0) != 0) what = key + ": " + what;  // an HDF5 reader's "FILE: problem"
  std::fprintf(stderr, "error: %s: %s%s\n", scene_file.c_str(), what.c_str(),
               scene_file_line_note(scene_file, key).c_str());
  return 2;
}

// What a resumed run's directory holds already of the files the estimate counts.
double outputs_written(const std::filesystem::path& dir) {
  double total = 0;
  std::error_code ec;
  for (const char* name : {"timeseries.h5", "snapshots.h5"})
    if (const auto size = std::filesystem::file_size(dir / name, ec); !ec)
      total += static_cast<double>(size);
  for (const auto& e : std::filesystem::directory_iterator(dir / "checkpoints", ec))
    if (std::error_code e2; e.is_regular_file(e2)) {
      const auto size = e.file_size(e2);
      if (!e2) total += static_cast<double>(size);
    }
  return total;
}

int cmd_run(const std::string& file, std::optional<double> revolutions, const std::string& out,
            int threads) {
  app::StopSignals stop;  // first: before the engine starts any thread
  Scene scene = load_scene_file(file);
  if (revolutions) scene.revolutions = *revolutions;
  if (threads > 0) scene.threads = threads;
  validate_scene(scene);
  // A start from a file counts the file's grains. A fresh run needs the file (a scene error,
  // as validate says); a resumed one goes on from its own checkpoints without it.
  Scene counted = scene;
  std::string n_text;
  if (scene.fill.initial == InitialState::kFromFile) {
    try {
      counted = scene_with_particles_from_file(scene);
    } catch (const std::exception& e) {
      std::error_code ec;
      const auto ckpts = std::filesystem::path(out) / "checkpoints";
      if (!std::filesystem::exists(ckpts, ec) || std::filesystem::is_empty(ckpts, ec)) {
        return report_from_file_error(file, e);
      }
      n_text = "as in its checkpoints";
    }
  }
  const auto q = derive(counted);
  if (n_text.empty()) n_text = std::to_string(q.n);
  std::printf(
      "# %s: N = %s, D = %g, L = %g, Omega = %g, dt = %g, to revolution %g (%.0f steps from t = 0 "
      "at this Omega)\n",
      scene.name.c_str(), n_text.c_str(), scene.drum.diameter, scene.drum.length, scene.drum.omega,
      scene.dt, scene.revolutions, q.total_steps);
  std::printf("# output: %s\n", out.c_str());
  keep_users_scene_text(file, out, scene);
  std::filesystem::create_directories(out);
  app::RunLog log(std::filesystem::path(out) / "events.log");
  if (!log.problem().empty()) std::fprintf(stderr, "warning: %s\n", log.problem().c_str());
  log.begin(scene.threads, scene.revolutions);
  auto warnings = scene_warnings(scene, q);
  // (Not for a resume whose start file has gone: its N is the checkpoints', unknown here.)
  if (n_text == std::to_string(q.n))
    if (auto disk = disk_space_warning(counted, q.n, out, outputs_written(out)))
      warnings.push_back(*disk);
  for (const auto& w : warnings) {
    std::fprintf(stderr, "warning: %s\n", w.line().c_str());
    log.warning(w.line());
  }
  const bool tty = isatty(STDERR_FILENO);
  const auto t0 = std::chrono::steady_clock::now();
  RunObserver obs;
  double planned = scene.revolutions;
  // The speed is measured from this process's first sample: a resumed run began elsewhere.
  std::optional<double> first_rev;
  obs.on_sample = [&](const Sample& s) {
    if (!first_rev) first_rev = s.revolutions;
    if (tty) std::fprintf(stderr, "\r\033[K");
    std::printf("rev %9.3f  step %10lld  S_a %7.4f  S_r %8.4f  KE %9.4f  bands %3d  %6.2f Mps/s\n",
                s.revolutions, static_cast<long long>(s.step), s.s_a, s.s_r, s.kinetic_energy,
                s.bands, s.particle_steps_per_second / 1e6);
    std::fflush(stdout);
    if (tty) {
      const double frac = std::clamp(s.revolutions / planned, 0.0, 1.0);
      const double el = seconds_since(t0);
      const int w = 30, fill = static_cast<int>(frac * w);
      const double done = s.revolutions - *first_rev;
      std::fprintf(
          stderr, "[%s%s] %5.1f%%  ETA %s", std::string(fill, '#').c_str(),
          std::string(w - fill, '.').c_str(), 100 * frac,
          eta_text(done > 0 ? el * std::max(0.0, planned - s.revolutions) / done : -1).c_str());
    }
  };
  obs.on_event = [&](const RunEvent& e) {
    log.event(e);
    // The run's errors are printed here, once: a failed run's last error is one of them.
    if (e.kind == EventKind::kError || e.kind == EventKind::kWarning)
      std::fprintf(stderr, "%s%s: %s\n", tty ? "\r\033[K" : "",
                   e.kind == EventKind::kError ? "error" : "warning", e.message.c_str());
    else if (e.kind == EventKind::kResumed && !e.message.empty())
      std::printf("# %s\n", e.message.c_str());
  };
  // The driver goes before the process ends as a signal would: it closes the output files.
  std::optional<RunDriver> driver;
  try {
    driver.emplace(scene, out, obs);
  } catch (const std::exception& e) {
    log.not_started(e.what(), seconds_since(t0));
    throw;
  }
  stop.watch(*driver);
  // Declared after the driver, so gone before it, even if run() (which throws nothing: its
  // errors are its outcome) ever did: no signal can reach a driver that is gone.
  const struct RunOver {
    app::StopSignals& stop;
    ~RunOver() { stop.run_over(); }
  } run_over{stop};
  const auto outcome = driver->run();
  stop.run_over();
  if (tty) std::fprintf(stderr, "\r\033[K");
  const int sig = stop.received();
  std::string how(outcome_name(outcome));
  if (sig != 0) how += std::string(" after SIG") + sigabbrev_np(sig);
  log.end(how, driver->step(), driver->revolutions_done(), seconds_since(t0));
  int rc = 1;
  switch (outcome) {
    case RunOutcome::kFinished:
      std::printf("# finished; checkpoint %s\n", driver->latest_checkpoint().string().c_str());
      rc = 0;
      break;
    case RunOutcome::kPaused:
      std::printf("# paused at revolution %.3f; run the same command again to resume\n",
                  driver->revolutions_done());
      rc = driver->last_error().empty() ? 0 : 1;
      break;
    case RunOutcome::kCancelled:
    case RunOutcome::kFailed:
      break;
  }
  driver.reset();  // closes the output files
  // Stopped by a signal, and nothing else went wrong: end as the signal would. A failure
  // (a checkpoint that could not be written) keeps its own status.
  if (stop.received() != 0 && rc == 0) stop.end_as_signalled();
  return rc;
}

int cmd_validate(const std::string& file, std::optional<double> mm) {
  const Scene scene = load_scene_file(file);
  validate_scene(scene);
  // A start from a file: counted (and checked readable) as the run will load it.
  Scene loaded = scene;
  if (scene.fill.initial == InitialState::kFromFile) {
    try {
      loaded = scene_with_particles_from_file(scene);
    } catch (const std::exception& e) {
      return report_from_file_error(file, e);
    }
  }
  const auto q = derive(loaded, mm);
  std::printf("%s: valid\n", file.c_str());
  std::printf("  N                    %lld (%lld small, %lld big, big fraction %.4f)\n",
              static_cast<long long>(q.n), static_cast<long long>(q.n_small),
              static_cast<long long>(q.n_big), q.big_fraction);
  std::printf("  fill density rho     %.3f\n", fill_density(loaded, q.n));
  std::printf("  masses (nominal)     small %.4f, big %.4f\n", q.mass_small, q.mass_big);
  std::printf("  collision time t_c   %.5f (restitution %.3f; lightest grains, d = %.4f)\n",
              q.collision_time, q.restitution, q.smallest_diameter);
  std::printf("  dt / t_c             %.4f (t_c = %.1f steps)\n", q.dt_over_collision_time,
              1.0 / q.dt_over_collision_time);
  if (q.tangential_omega_dt > 0)
    std::printf("  tangential spring    omega_t dt = %.3f (%.1f steps per half period)\n",
                q.tangential_omega_dt, std::numbers::pi / q.tangential_omega_dt);
  if (std::isinf(q.froude))
    std::printf("  Froude number        infinite (gravity = 0)\n");
  else
    std::printf("  Froude number        %.4f\n", q.froude);
  if (scene.drum.wall == WallKind::kGrains) {
    std::printf(
        "  curved wall          lattice of fixed grains, d_w = %g, %lld around x %lld rings\n",
        scene.drum.wall_grain_diameter, static_cast<long long>(q.wall_grains_around),
        static_cast<long long>(q.wall_rings));
  } else {
    std::printf("  curved wall          image grain (drum.wall = \"image\")\n");
  }
  std::printf("  steps / revolution   %.1f, run about %.0f steps\n", q.steps_per_revolution,
              q.total_steps);
  std::printf(
      "  bed depth h          %.1f (base compressed by h g / k_n = %.1f%%; one heavier grain's\n"
      "                       weight on a contact: %.1f%%; a blow-up at %.0f%%)\n",
      q.bed_depth, 100 * q.base_compression, 100 * q.weight_compression, 100 * kBlowUpOverlap);
  const OutputSizes sizes = estimate_output_sizes(loaded, q.n);
  std::printf("  outputs at the end   time series %s (%lld samples)",
              byte_text(sizes.timeseries_bytes).c_str(), static_cast<long long>(sizes.samples));
  if (sizes.snapshot_frames > 0)
    std::printf("; snapshots %s before compression (%lld frames)",
                byte_text(sizes.snapshot_bytes).c_str(),
                static_cast<long long>(sizes.snapshot_frames));
  std::printf(
      ";\n                       checkpoints about %s each, %d kept; about %s in all "
      "(%s while writing)\n",
      byte_text(sizes.checkpoint_bytes).c_str(), sizes.checkpoints_kept,
      byte_text(sizes.at_rest_bytes()).c_str(), byte_text(sizes.total_bytes()).c_str());
  if (q.time_unit_s) {
    std::printf("  time unit T_MD       %.5f s (particle size %g mm)\n", *q.time_unit_s, *mm);
    std::printf("  rotation rate        %.2f rpm\n", *q.rpm);
  } else if (mm) {
    std::printf("  time unit T_MD       none: gravity sets it, and this scene has none\n");
  }
  for (const auto& w : scene_warnings(scene, q)) std::printf("warning: %s\n", w.line().c_str());
  return 0;
}

int cmd_analyze(const std::string& file, const std::string& profiles,
                const io::AnalysisOptions& options) {
  io::AnalysisResult result;
  try {
    result = io::analyze_snapshot_file(file, options);
  } catch (const io::BinError& e) {  // a usage error: the option, its value, the range
    std::fprintf(stderr, "error: %s %g: %s\n", e.axial ? "--axial-bin" : "--radial-bin", e.value,
                 e.reason.c_str());
    return 2;
  }
  for (const auto& w : result.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (profiles.empty())
    io::write_analysis_table(std::cout, result);
  else
    io::write_profiles_table(std::cout, result, profiles == "radial");
  return 0;
}

// A finite number > 0 (CLI11 prints "--OPTION: " and the text); desc is what --help shows.
CLI::Validator positive(const std::string& what, const std::string& desc) {
  return CLI::Validator(
      [what](std::string& v) {
        double x = 0;
        try {
          std::size_t used = 0;
          x = std::stod(v, &used);
          if (used != v.size()) x = 0;
        } catch (const std::exception&) {
        }
        return std::isfinite(x) && x > 0 ? std::string()
                                         : "must be a finite " + what + " > 0, got " + v;
      },
      desc);
}

// A misspelt command or option is left over as an extra word, for which CLI11 would only say
// that a subcommand is required: name the word and the commands (as grancyl-client does).
bool report_unknown_command(const CLI::App& app) {
  if (!app.get_subcommands().empty() || app.remaining().empty()) return false;
  const std::string word = app.remaining().front();
  if (word.starts_with("-")) {
    std::fprintf(stderr, "grancyl: unknown option '%s' (grancyl --help lists them)\n",
                 word.c_str());
    return true;
  }
  std::string names;
  for (const CLI::App* sub : app.get_subcommands({}))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  std::fprintf(stderr, "grancyl: unknown command '%s'; the commands: %s%s\n", word.c_str(),
               names.c_str(),
               word == "help" ? " (help: grancyl --help, or grancyl COMMAND --help)" : "");
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  // OpenMP reads its wait policy when the process starts. libgomp's default spins for about
  // 300,000 iterations at every barrier, which makes a run up to 10x slower when the cores are
  // shared (validation/notes.md); sleeping at once (OMP_WAIT_POLICY=PASSIVE) costs a thread
  // wake-up at each of a step's parallel regions, 13 % of run E's step on two idle cores. A
  // short spin catches the gaps between regions and gives up quickly on a busy machine
  // (docs/performance.md). Unless the user chose a policy, start again with it.
  if (std::getenv("OMP_WAIT_POLICY") == nullptr && std::getenv("GOMP_SPINCOUNT") == nullptr) {
    ::setenv("GOMP_SPINCOUNT", "3000", 1);
    ::execv("/proc/self/exe", argv);  // returns only on failure: carry on with the default
  }
  CLI::App app{"grancyl: granular segregation in a rotating cylinder (Rapaport 2007 model)"};
  app.require_subcommand(1);
  std::string scene_file, out = "grancyl-out", analyze_file, profiles;
  std::optional<double> revolutions, mm;
  int threads = 0;
  auto* run = app.add_subcommand("run", "run a scene in-process, one line per sample");
  run->add_option("scene", scene_file, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  run->add_option("--revolutions", revolutions,
                  "run length in revolutions (default: the scene's revolutions)");
  run->add_option("--out", out,
                  "output directory: checkpoints, time series, snapshots, events.log "
                  "(default: grancyl-out)");
  run->add_option("--threads", threads,
                  "worker threads (default, and 0: the scene's threads, whose own 0 is all "
                  "cores)")
      ->check(CLI::Range(0, 4096));
  auto* val = app.add_subcommand("validate", "check a scene file and print derived quantities");
  val->add_option("scene", scene_file, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  val->add_option("--particle-mm", mm,
                  "small-particle size in mm, for physical units (default: none, no physical "
                  "units)")
      ->check(positive("size in mm", "MM > 0"));
  auto* ana = app.add_subcommand("analyze", "recompute S_a, S_r, bands and profiles from a file");
  ana->add_option("file", analyze_file, "H5MD snapshot or checkpoint file")
      ->required()
      ->check(CLI::ExistingFile);
  ana->add_option("--profiles", profiles,
                  "print the axial or radial space-time profile instead (default: none, the "
                  "S_a, S_r and bands table)")
      ->check(CLI::IsMember({"axial", "radial"}));
  io::AnalysisOptions bins;
  const CLI::Validator positive_length = positive("length", "LENGTH > 0");
  ana->add_option("--axial-bin", bins.slice_width,
                  "S_a slice width and axial profile bin, at most L (default: the run's "
                  "output.axial_bin, else 2.5)")
      ->check(positive_length);
  ana->add_option("--radial-bin", bins.depth_bin,
                  "radial profile depth bin, at most D/2 (default: the run's output.radial_bin, "
                  "else 1.0)")
      ->check(positive_length);
  app.footer(
      "Ctrl-C, SIGTERM and SIGHUP pause a run with a checkpoint, and the process then ends as\n"
      "the signal would (130, 143, 129 in a shell); a second signal stops it at once. The same\n"
      "command resumes it.\n"
      "Exit status: 0 ok (the run finished), 1 the run failed, or an output (or the file given\n"
      "to analyze) could not be read or written (a failed write pauses the run: make room and\n"
      "run again), 2 a usage error, a missing file or an invalid scene (fill.from_file\n"
      "included).");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (report_unknown_command(app)) return 2;
    const int rc = app.exit(e);  // prints the help or the error
    return rc == 0 ? 0 : 2;      // CLI11's own codes (105 for a missing file) are not ours
  }
  try {
    if (*run) return cmd_run(scene_file, revolutions, out, threads);
    if (*val) return cmd_validate(scene_file, mm);
    if (*ana) return cmd_analyze(analyze_file, profiles, bins);
  } catch (const SceneError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
