// grancyl-client: a thin command-line client over grancyld's gRPC API (grancyl.v1).
#ifdef GRANCYL_HAVE_RENDER
#include "grancyl/render/cli.hpp"
#endif
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "interrupt.hpp"

namespace gc = grancyl::client;

namespace {

// A subcommand whose action needs a connection to the server.
template <class F>
void on_run(CLI::App* cmd, std::function<int()>& action, gc::GlobalOptions& g, F f) {
  cmd->callback([&action, &g, f] {
    action = [&g, f] {
      gc::Connection c(g);
      return f(c);
    };
  });
}

}  // namespace

int main(int argc, char** argv) {
  // gRPC's own log lines (a root certificate it cannot load, a failed handshake) would come
  // before the one line that says what to do; GRPC_VERBOSITY=ERROR (or DEBUG) shows them.
  // Read at gRPC's initialisation, which the first channel does.
  ::setenv("GRPC_VERBOSITY", "NONE", 0);
  gc::install_interrupt_handling();
  gc::GlobalOptions g;
  std::function<int()> action;

  CLI::App app{
      "Control grancyld runs of the rotating-drum segregation model: submit scenes, "
      "watch their progress, fetch their files and plot their segregation.",
      "grancyl-client"};
  app.require_subcommand(1);
  app.fallthrough();  // global options may follow the command too
  app.add_option("--server", g.server, "grancyld address, host:port")
      ->envname("GRANCYL_SERVER")
      ->capture_default_str();
  app.add_option("--tls-ca", g.tls_ca,
                 "PEM file of the CA that signed the server's certificate "
                 "(enables TLS)");
  app.add_option("--tls-cert", g.tls_cert,
                 "PEM client certificate, for servers that require one "
                 "(with --tls-key and --tls-ca)");
  app.add_option("--tls-key", g.tls_key, "PEM private key of --tls-cert");
  app.add_option("--tls-server-name", g.tls_server_name,
                 "name to check the server's certificate against (default: the --server host)");
  app.add_option("--token", g.token, "bearer token sent with every call")->envname("GRANCYL_TOKEN");
  app.add_flag("--json", g.json, "machine-readable output: one JSON object per line");
  app.add_option("--timeout", g.timeout,
                 "seconds allowed for each call, and for connecting "
                 "before a stream")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            double v = 0;
            if (!CLI::detail::lexical_cast(text, v) || !std::isfinite(v) || v < 0.001 || v > 1e6)
              return "give seconds in [0.001, 1e6], e.g. --timeout 30";
            return {};
          },
          "SECONDS"))
      ->capture_default_str();
  app.footer(
      "Exit status: 0 ok, 2 usage error, 3 server error, 4 server unreachable, 130/143\n"
      "interrupted (Ctrl-C/SIGTERM) where there is nothing to end cleanly: before a stream\n"
      "is open, during fetch or plot, before snapshot's first frame (docs/client.md).\n"
      "Run `grancyl-client COMMAND --help` for a command's options.");

  gc::SubmitArgs submit;
  auto* cmd = app.add_subcommand("submit", "submit a scene (TOML file); prints the run id");
  cmd->add_option("scene", submit.scene_file, "scene file, as for `grancyl run`")->required();
  auto* start = cmd->add_flag("--start", submit.start, "queue the run at once");
  cmd->add_flag("--wait", submit.wait,
                "start it and follow its progress until it ends (exit 3 if it fails)")
      ->excludes(start);
  cmd->add_option("--id", submit.run_id, "choose the run id ([a-z0-9-]{1,64})");
  cmd->add_flag("--validate", submit.validate_only,
                "only check the scene and print it fully resolved; creates nothing");
  on_run(cmd, action, g, [&submit](gc::Connection& c) { return gc::submit_command(c, submit); });

  gc::ListArgs list;
  cmd = app.add_subcommand("list", "list the runs, newest first");
  cmd->add_option("--state", list.states,
                  "only runs in this state (repeatable): submitted, "
                  "queued, running, paused, finished, ...");
  on_run(cmd, action, g, [&list](gc::Connection& c) { return gc::list_command(c, list); });

  gc::StatusArgs status;
  cmd = app.add_subcommand("status", "show one run's state and progress");
  cmd->add_option("id", status.run_id, "run id")->required();
  cmd->add_flag("--scene", status.scene, "also print the run's canonical scene");
  on_run(cmd, action, g, [&status](gc::Connection& c) { return gc::status_command(c, status); });

  gc::ControlArgs control;
  struct ControlCommand {
    const char* name;
    const char* help;
    gc::Control what;
    bool can_wait;
  };
  for (const ControlCommand& cc :
       {ControlCommand{"start", "queue a submitted run", gc::Control::kStart, false},
        ControlCommand{"pause", "pause a run (it writes a checkpoint)", gc::Control::kPause, true},
        ControlCommand{"resume", "resume a paused or interrupted run", gc::Control::kResume, false},
        ControlCommand{"checkpoint", "have a running run write a checkpoint now",
                       gc::Control::kCheckpoint, true},
        ControlCommand{"cancel", "cancel a run (it cannot be resumed)", gc::Control::kCancel,
                       false}}) {
    cmd = app.add_subcommand(cc.name, cc.help);
    cmd->add_option("id", control.run_id, "run id")->required();
    if (cc.can_wait)
      cmd->add_flag("--wait", control.wait, "return only when done (up to --timeout)");
    const gc::Control what = cc.what;
    on_run(cmd, action, g,
           [&control, what](gc::Connection& c) { return gc::control_command(c, what, control); });
  }

  gc::SteerArgs steer;
  cmd = app.add_subcommand("steer",
                           "set a live run's drum speed Omega (rad per MD time unit; "
                           "negative turns it the other way); logged, kept across restarts");
  cmd->add_option("id", steer.run_id, "run id")->required();
  cmd->add_option("omega", steer.omega, "the new Omega, non-zero")->required();
  on_run(cmd, action, g, [&steer](gc::Connection& c) { return gc::steer_command(c, steer); });

  gc::EventsArgs events;
  cmd = app.add_subcommand("events", "print a run's event log");
  cmd->add_option("id", events.run_id, "run id")->required();
  cmd->add_flag("-f,--follow", events.follow,
                "keep printing new events until the run ends "
                "(Ctrl-C stops, the run goes on)");
  cmd->add_option("--after", events.after, "only events with a higher sequence number");
  on_run(cmd, action, g, [&events](gc::Connection& c) { return gc::events_command(c, events); });

  std::string watch_id;
  cmd = app.add_subcommand("watch",
                           "follow a run live: revolution, S_a, S_r, throughput, ETA "
                           "(Ctrl-C stops watching, the run goes on)");
  cmd->add_option("id", watch_id, "run id")->required();
  on_run(cmd, action, g, [&watch_id](gc::Connection& c) { return gc::watch_command(c, watch_id); });

  gc::FetchArgs fetch;
  cmd = app.add_subcommand("fetch", "download a run's files; run again to resume or update");
  cmd->add_option("id", fetch.run_id, "run id")->required();
  cmd->add_option("-o,--out", fetch.out_dir, "directory to download into")->required();
  cmd->add_option("--name", fetch.names,
                  "only artifacts with this name or glob (repeatable), "
                  "e.g. --name 'checkpoints/*'");
  cmd->add_option("--chunk-kib", fetch.chunk_kib, "chunk size in KiB (server default 1024)")
      ->check(CLI::Range(0, 4096));
  on_run(cmd, action, g, [&fetch](gc::Connection& c) { return gc::fetch_command(c, fetch); });

  gc::SnapshotArgs snapshot;
  cmd = app.add_subcommand("snapshot", "save the run's newest particle frame as an H5MD file");
  cmd->add_option("id", snapshot.run_id, "run id")->required();
  cmd->add_option("-o,--out", snapshot.out_file, "H5MD file to write")->required();
  cmd->add_option("--fraction", snapshot.fraction, "keep this fraction of the particles (0, 1]");
  cmd->add_option("--species", snapshot.species, "only small or big particles")
      ->check(CLI::IsMember({"small", "big"}));
  cmd->add_option("--slab", snapshot.slab, "only particles with z0 <= z <= z1, as z0:z1");
  on_run(cmd, action, g,
         [&snapshot](gc::Connection& c) { return gc::snapshot_command(c, snapshot); });

  std::string health_service;
  cmd = app.add_subcommand("health",
                           "ask grancyld whether it is serving (grpc.health.v1); exit 0 "
                           "if it is (for container health checks)");
  cmd->add_option("--service", health_service,
                  "a service's status instead of the server's, "
                  "e.g. grancyl.v1.Grancyl");
  on_run(cmd, action, g,
         [&health_service](gc::Connection& c) { return gc::health_command(c, health_service); });

  gc::PlotArgs plot;
  cmd = app.add_subcommand("plot",
                           "draw the paper's pictures as PNG files: axial and radial "
                           "space-time plots, S_a and S_r, surface profile");
  cmd->add_option("id", plot.run_id, "run id (or use --file)");
  cmd->add_option("--file", plot.file, "a run's time-series file instead of a run on the server");
  cmd->add_option("--snapshot", plot.snapshot_file,
                  "with --file: H5MD snapshots for the surface profile (last 10 frames averaged)");
  cmd->add_option("-o,--out", plot.out_dir, "directory for the PNG files")->required();
  cmd->callback([&] { action = [&] { return gc::plot_command(g, plot); }; });

#ifdef GRANCYL_HAVE_RENDER
  // Pictures of the drum: of an H5MD snapshot file (offline, no server), or of a live run,
  // whose newest frame comes through the snapshot stream into a temporary H5MD file first.
  grancyl::render::RenderArgs render_args;
  gc::SnapshotArgs render_live;
  cmd = app.add_subcommand("render",
                           "draw particle pictures (PNG) of an H5MD snapshot file, or "
                           "of a live run with --run ID: oblique, top, axial and slice "
                           "views, filters, tracked selections, frame sequences");
  grancyl::render::define_render_options(*cmd, render_args);
  cmd->get_option("file")->required(false);
  cmd->add_option("--run", render_live.run_id,
                  "render the newest frame of this run on the server (instead of a file)");
  cmd->callback([&] {
    action = [&]() -> int {
      if (render_live.run_id.empty() == render_args.file.empty())
        throw gc::ClientError(gc::ExitCode::kUsage,
                              "render: give either an H5MD file or --run ID (see --help)");
      std::filesystem::path tmp;
      if (!render_live.run_id.empty()) {
        // Options are checked before the wait for a frame, which can be long on a queued run.
        try {
          grancyl::render::check_render_args(render_args);
        } catch (const std::invalid_argument& e) {
          throw gc::ClientError(gc::ExitCode::kUsage, std::string("render: ") + e.what());
        }
        tmp = std::filesystem::temp_directory_path() /
              ("grancyl-render-" + std::to_string(::getpid()) + ".h5");
        render_live.out_file = tmp.string();
        render_live.quiet = true;  // the temporary file is no one's business
        gc::Connection c(g);
        if (const int rc = gc::snapshot_command(c, render_live); rc != 0) return rc;
        render_args.file = render_live.out_file;
      }
      int rc = grancyl::render::run_render(render_args, "grancyl-client render");
      if (rc == 1) rc = static_cast<int>(gc::ExitCode::kUsage);  // an output not written
      if (!tmp.empty()) {
        std::error_code ec;
        std::filesystem::remove(tmp, ec);
        std::filesystem::remove(std::filesystem::path(tmp.string() + ".xmf"), ec);
        std::filesystem::remove(std::filesystem::path(tmp).replace_extension(".xmf"), ec);
      }
      return rc;
    };
  });
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // A misspelt command or option is left over as an extra word; CLI11 would only say that
    // a subcommand is required.
    const std::vector<std::string> left = app.remaining();  // a copy
    if (app.get_subcommands().empty() && !left.empty()) {
      const std::string& word = left.front();
      if (word.starts_with("-")) {
        std::fprintf(stderr,
                     "grancyl-client: unknown option '%s' (grancyl-client --help lists them)\n",
                     word.c_str());
        return static_cast<int>(gc::ExitCode::kUsage);
      }
      std::string names;
      for (const CLI::App* sub : app.get_subcommands({}))
        names += (names.empty() ? "" : ", ") + sub->get_name();
      std::fprintf(stderr, "grancyl-client: unknown command '%s'; the commands: %s%s\n",
                   word.c_str(), names.c_str(),
                   word == "help" ? " (help: grancyl-client --help, or COMMAND --help)" : "");
      return static_cast<int>(gc::ExitCode::kUsage);
    }
    const int rc = app.exit(e);
    return rc == 0 ? 0 : static_cast<int>(gc::ExitCode::kUsage);
  }
  try {
    return action();
  } catch (const gc::ClientError& e) {
    std::fprintf(stderr, "grancyl-client: %s\n", e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "grancyl-client: %s\n", e.what());
    return static_cast<int>(gc::ExitCode::kServer);
  }
}
