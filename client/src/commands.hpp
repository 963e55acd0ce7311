// grancyl-client's commands. Each returns the process exit code, prints its results on
// stdout (JSON with --json) and throws ClientError for anything that went wrong.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "connection.hpp"

namespace grancyl::client {

struct SubmitArgs {
  std::string scene_file;
  std::string run_id;  // client-chosen id, empty: the server's
  bool start = false;
  bool wait = false;  // start, then follow until the run ends
  bool validate_only = false;
};
int submit_command(Connection& c, const SubmitArgs& a);

struct ListArgs {
  std::vector<std::string> states;
};
int list_command(Connection& c, const ListArgs& a);

struct StatusArgs {
  std::string run_id;
  bool scene = false;  // print the canonical scene TOML too
};
int status_command(Connection& c, const StatusArgs& a);

enum class Control { kPause, kResume, kCheckpoint, kCancel, kStart };
struct ControlArgs {
  std::string run_id;
  bool wait = false;  // pause / checkpoint: until done (bounded by --timeout)
};
int control_command(Connection& c, Control what, const ControlArgs& a);

// steer ID OMEGA: the drum's new angular velocity (SetOmega), kept across restarts.
struct SteerArgs {
  std::string run_id;
  double omega = 0;  // Omega [rad / MD time]; negative turns the drum the other way
};
int steer_command(Connection& c, const SteerArgs& a);

struct EventsArgs {
  std::string run_id;
  bool follow = false;
  long long after = 0;
};
int events_command(Connection& c, const EventsArgs& a);

int watch_command(Connection& c, const std::string& run_id);

struct FetchArgs {
  std::string run_id;
  std::string out_dir;
  std::vector<std::string> names;  // only these artifacts; empty: all
  int chunk_kib = 0;               // 0: the server's default
};
int fetch_command(Connection& c, const FetchArgs& a);

struct SnapshotArgs {
  std::string run_id;
  std::string out_file;
  std::optional<double> fraction;  // unset: all particles
  std::string species;             // "small", "big" or empty (both)
  std::string slab;                // "z0:z1" or empty
  bool quiet = false;              // no line on stdout (render --run's temporary frame)
};
int snapshot_command(Connection& c, const SnapshotArgs& a);

// health [--service NAME]: grpc.health.v1 Check; 0 when SERVING, 3 otherwise, 4 unreachable.
int health_command(Connection& c, const std::string& service);

struct PlotArgs {
  std::string run_id;         // either a run on the server ...
  std::string file;           // ... or a time-series file
  std::string snapshot_file;  // with --file: H5MD snapshots for the surface profile
  std::string out_dir;
};
// Connects only for a run ID.
int plot_command(const GlobalOptions& g, const PlotArgs& a);

}  // namespace grancyl::client
