// grancyld settings: defaults < TOML config file (--config) < command-line flags.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>

namespace grancyl::server {

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";  // host:port; port 0 picks a free one
  std::filesystem::path data_dir = "grancyl-data";
  int max_concurrent_runs = 1;  // worker threads, one run each
  int threads_per_run = 0;      // engine threads per run; 0: cores / runs
  int max_queued_runs = 64;
  std::int64_t max_particles = 0;            // per run; 0: no limit
  int max_streams = 64;                      // concurrent server streams
  int max_streams_per_client = 16;           // per client address; 0: no per-client limit
  std::int64_t max_particle_steps = 0;       // N x planned steps per run; 0: no limit
  int max_active_runs = 256;                 // runs not yet finished/cancelled/failed; 0: no limit
  int max_receive_message_bytes = 64 << 20;  // largest request message [bytes]
  int max_send_message_bytes = 64 << 20;     // largest response message [bytes]
  double max_snapshot_fps = 60;              // highest StreamSnapshots max_frames_per_second
  double stream_stall_timeout =
      120;                // cancel a stream whose client reads nothing this long [s]; 0: never
  double keepalive = 60;  // ping idle connections this often [s]; 0: never
  // Access control (docs/api.md "Access control").
  std::filesystem::path tls_cert;       // server certificate chain (PEM); TLS when set
  std::filesystem::path tls_key;        // its private key (PEM)
  std::filesystem::path tls_client_ca;  // if set, clients must present a cert it signed
  std::filesystem::path token_file;     // if set, bearer tokens (one per line) required
  std::string log_level = "info";       // trace, debug, info, warn, error, off
  std::filesystem::path port_file;      // if set, the bound port is written here
  double shutdown_timeout = 120;        // seconds to wait for runs to checkpoint [s]
};

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Applies the keys of a TOML config file that are not in `keep` (options given as flags) and
// returns the keys it applied. Throws ConfigError on syntax errors, unknown keys and wrong
// types.
std::set<std::string> apply_config_file(const std::filesystem::path& file,
                                        const std::set<std::string>& keep, ServerConfig& cfg);

// Where the settings came from, so that an error names a setting as it was given:
// "--max-concurrent-runs 0" for a flag, "FILE: max_concurrent_runs = 0" for a config key.
struct ConfigOrigin {
  std::filesystem::path file;       // the --config file, if any
  std::set<std::string> from_file;  // keys (with '_') that file set
};

// Range checks and derived defaults (threads_per_run 0 -> cores / max_concurrent_runs).
void finalize_config(ServerConfig& cfg, const ConfigOrigin& origin = {});

struct CommandLine {
  std::optional<ServerConfig> config;  // empty: exit with exit_code (after --help or an error)
  int exit_code = 0;
  std::string error;  // a bad setting's message, as printed (without the "grancyld: " prefix)
};
CommandLine parse_command_line(int argc, char** argv);

}  // namespace grancyl::server
