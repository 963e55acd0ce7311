#include "config.hpp"

#include <toml++/toml.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <thread>

namespace grancyl::server {
namespace {

constexpr const char* kKeys[] = {"listen",
                                 "data_dir",
                                 "max_concurrent_runs",
                                 "threads_per_run",
                                 "max_queued_runs",
                                 "max_particles",
                                 "max_streams",
                                 "log_level",
                                 "port_file",
                                 "shutdown_timeout",
                                 "max_streams_per_client",
                                 "max_particle_steps",
                                 "max_active_runs",
                                 "max_receive_message_bytes",
                                 "max_send_message_bytes",
                                 "max_snapshot_fps",
                                 "stream_stall_timeout",
                                 "keepalive",
                                 "tls_cert",
                                 "tls_key",
                                 "tls_client_ca",
                                 "token_file"};

template <class T>
T get(const toml::node& n, const std::filesystem::path& file, const std::string& key,
      const char* want) {
  if (auto v = n.value_exact<T>()) return *v;
  throw ConfigError(file.string() + ": " + key + " must be " + want);
}

// The shortest text that reads back as v ("0.5", "120").
std::string number_text(double v) {
  char buf[64];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string flag_of(std::string key) {
  std::replace(key.begin(), key.end(), '_', '-');
  return "--" + key;
}

}  // namespace

std::set<std::string> apply_config_file(const std::filesystem::path& file,
                                        const std::set<std::string>& keep, ServerConfig& cfg) {
  std::set<std::string> applied;
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw ConfigError(file.string() + ":" + std::to_string(e.source().begin.line) + ": " +
                      std::string(e.description()));
  }
  for (const auto& [k, value] : root) {
    const std::string key(k.str());
    const toml::node& node = value;  // a plain reference: lambdas may capture it
    if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys))
      throw ConfigError(file.string() + ": unknown key '" + key + "'");
    if (keep.count(key)) continue;
    applied.insert(key);
    auto int_of = [&](const char* want) {
      const auto v = get<std::int64_t>(node, file, key, want);
      if (v < INT32_MIN || v > INT32_MAX)
        throw ConfigError(file.string() + ": " + key + " = " + std::to_string(v) +
                          ": allowed range [-2147483648, 2147483647]");
      return static_cast<int>(v);
    };
    if (key == "listen")
      cfg.listen = get<std::string>(node, file, key, "a string");
    else if (key == "data_dir")
      cfg.data_dir = get<std::string>(node, file, key, "a string");
    else if (key == "port_file")
      cfg.port_file = get<std::string>(node, file, key, "a string");
    else if (key == "log_level")
      cfg.log_level = get<std::string>(node, file, key, "a string");
    else if (key == "max_concurrent_runs")
      cfg.max_concurrent_runs = int_of("an integer");
    else if (key == "threads_per_run")
      cfg.threads_per_run = int_of("an integer");
    else if (key == "max_queued_runs")
      cfg.max_queued_runs = int_of("an integer");
    else if (key == "max_streams")
      cfg.max_streams = int_of("an integer");
    else if (key == "max_particles")
      cfg.max_particles = get<std::int64_t>(node, file, key, "an integer");
    else if (key == "max_streams_per_client")
      cfg.max_streams_per_client = int_of("an integer");
    else if (key == "max_particle_steps")
      cfg.max_particle_steps = get<std::int64_t>(node, file, key, "an integer");
    else if (key == "max_active_runs")
      cfg.max_active_runs = int_of("an integer");
    else if (key == "max_receive_message_bytes")
      cfg.max_receive_message_bytes = int_of("an integer");
    else if (key == "max_send_message_bytes")
      cfg.max_send_message_bytes = int_of("an integer");
    else if (key == "tls_cert")
      cfg.tls_cert = get<std::string>(node, file, key, "a string");
    else if (key == "tls_key")
      cfg.tls_key = get<std::string>(node, file, key, "a string");
    else if (key == "tls_client_ca")
      cfg.tls_client_ca = get<std::string>(node, file, key, "a string");
    else if (key == "token_file")
      cfg.token_file = get<std::string>(node, file, key, "a string");
    else if (key == "shutdown_timeout" || key == "max_snapshot_fps" ||
             key == "stream_stall_timeout" || key == "keepalive") {
      const auto v = node.value<double>();
      if (!v) throw ConfigError(file.string() + ": " + key + " must be a number");
      (key == "shutdown_timeout"       ? cfg.shutdown_timeout
       : key == "max_snapshot_fps"     ? cfg.max_snapshot_fps
       : key == "stream_stall_timeout" ? cfg.stream_stall_timeout
                                       : cfg.keepalive) = *v;
    }
  }
  return applied;
}

void finalize_config(ServerConfig& cfg, const ConfigOrigin& origin) {
  // A setting as the user gave it: "FILE: key = value" from the config file, else
  // "--flag value" (a flag, or the default).
  const auto from_file = [&](const std::string& key) { return origin.from_file.count(key) > 0; };
  const auto given = [&](const std::string& key, const std::string& value) {
    if (from_file(key)) return origin.file.string() + ": " + key + " = " + value;
    return flag_of(key) + " " + value;
  };
  const auto text = [&](const std::string& key, const std::string& value) {
    return given(key, from_file(key)  ? "\"" + value + "\""
                      : value.empty() ? std::string("''")
                                      : value);
  };
  const auto number = [&](const std::string& key, double value) {
    return given(key, number_text(value));
  };
  const auto integer = [&](const std::string& key, std::int64_t value) {
    return given(key, std::to_string(value));
  };
  // Another setting named in the style of `like`'s origin.
  const auto name = [&](const std::string& key, const std::string& like) {
    return from_file(like) ? key : flag_of(key);
  };
  auto check = [](bool ok, const std::string& what) {
    if (!ok) throw ConfigError(what);
  };
  check(!cfg.listen.empty() && cfg.listen.find(':') != std::string::npos,
        text("listen", cfg.listen) + ": must be host:port, e.g. 127.0.0.1:50051");
  {
    // gRPC takes a numeric port modulo 65536 (99999 binds 34463): refuse one past 65535.
    // Anything else (a service name, unix:, unix-abstract:, ...) is gRPC's to judge.
    const std::string port = cfg.listen.substr(cfg.listen.rfind(':') + 1);
    const bool digits = !port.empty() && port.find_first_not_of("0123456789") == std::string::npos;
    check(!digits || (port.size() <= 5 && std::stoi(port) <= 65535),
          text("listen", cfg.listen) +
              ": the port must be a number in [0, 65535] (0: any free one), not '" + port + "'");
  }
  check(!cfg.data_dir.empty(), text("data_dir", cfg.data_dir.string()) + ": must not be empty");
  check(cfg.max_concurrent_runs >= 1 && cfg.max_concurrent_runs <= 1024,
        integer("max_concurrent_runs", cfg.max_concurrent_runs) + ": allowed range [1, 1024]");
  check(cfg.threads_per_run >= 0 && cfg.threads_per_run <= 4096,
        integer("threads_per_run", cfg.threads_per_run) +
            ": allowed range [0, 4096] (0: cores / concurrent runs)");
  check(cfg.max_queued_runs >= 0,
        integer("max_queued_runs", cfg.max_queued_runs) + ": must be >= 0 (0: no limit)");
  check(cfg.max_particles >= 0,
        integer("max_particles", cfg.max_particles) + ": must be >= 0 (0: no limit)");
  check(cfg.max_streams >= 1, integer("max_streams", cfg.max_streams) + ": must be >= 1");
  check(cfg.shutdown_timeout > 0,
        number("shutdown_timeout", cfg.shutdown_timeout) + ": must be > 0 [s]");
  check(cfg.max_streams_per_client >= 0,
        integer("max_streams_per_client", cfg.max_streams_per_client) +
            ": must be >= 0 (0: no limit)");
  check(cfg.max_particle_steps >= 0,
        integer("max_particle_steps", cfg.max_particle_steps) + ": must be >= 0 (0: no limit)");
  check(cfg.max_active_runs >= 0,
        integer("max_active_runs", cfg.max_active_runs) + ": must be >= 0 (0: no limit)");
  check(cfg.max_receive_message_bytes >= 4096,
        integer("max_receive_message_bytes", cfg.max_receive_message_bytes) +
            ": allowed range [4096, 2147483647]");
  check(cfg.max_send_message_bytes >= 65536,
        integer("max_send_message_bytes", cfg.max_send_message_bytes) +
            ": allowed range [65536, 2147483647]");
  check(cfg.stream_stall_timeout >= 0,
        number("stream_stall_timeout", cfg.stream_stall_timeout) + ": must be >= 0 (0: never)");
  check(cfg.keepalive == 0 || (cfg.keepalive >= 10 && cfg.keepalive <= 86400),
        number("keepalive", cfg.keepalive) + ": allowed range [10, 86400] s, or 0 for no pings");
  check(cfg.max_snapshot_fps > 0 && cfg.max_snapshot_fps <= 1000,
        number("max_snapshot_fps", cfg.max_snapshot_fps) + ": allowed range (0, 1000]");
  if (cfg.tls_cert.empty() != cfg.tls_key.empty()) {
    const std::string set = cfg.tls_cert.empty() ? "tls_key" : "tls_cert";
    const std::string missing = cfg.tls_cert.empty() ? "tls_cert" : "tls_key";
    throw ConfigError(text(set, (cfg.tls_cert.empty() ? cfg.tls_key : cfg.tls_cert).string()) +
                      ": needs " + name(missing, set) +
                      " too: give both (TLS) or neither (plaintext)");
  }
  check(cfg.tls_client_ca.empty() || !cfg.tls_cert.empty(),
        text("tls_client_ca", cfg.tls_client_ca.string()) + ": needs " +
            name("tls_cert", "tls_client_ca") + " and " + name("tls_key", "tls_client_ca") +
            " (client certificates are checked over TLS)");
  static constexpr const char* kLevels[] = {"trace", "debug",    "info", "warn",
                                            "error", "critical", "off"};
  check(std::find(std::begin(kLevels), std::end(kLevels), cfg.log_level) != std::end(kLevels),
        text("log_level", cfg.log_level) +
            ": must be one of trace, debug, info, warn, error, critical, off");
  if (cfg.threads_per_run == 0) {
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    cfg.threads_per_run = std::max(1, cores / cfg.max_concurrent_runs);
  }
}

CommandLine parse_command_line(int argc, char** argv) {
  ServerConfig cfg;
  std::string config_file;
  std::string data_dir = cfg.data_dir.string(), port_file;
  std::string tls_cert, tls_key, tls_client_ca, token_file;
  CLI::App app{"grancyld: granular rotating-drum simulation service (gRPC API grancyl.v1)",
               "grancyld"};
  app.add_option("--config", config_file, "TOML config file (keys as the long flags, with '_')")
      ->check(CLI::ExistingFile);
  app.add_option("--listen", cfg.listen, "address to serve on, host:port (port 0: any free one)")
      ->capture_default_str();
  app.add_option("--data-dir", data_dir, "registry and run directories (<data-dir>/runs/<run-id>/)")
      ->capture_default_str();
  app.add_option("--max-concurrent-runs", cfg.max_concurrent_runs,
                 "runs stepping at once; more wait in the queue")
      ->capture_default_str();
  app.add_option("--threads-per-run", cfg.threads_per_run,
                 "engine threads per run (0: cores / concurrent runs)")
      ->capture_default_str();
  app.add_option("--max-queued-runs", cfg.max_queued_runs,
                 "queued runs before RESOURCE_EXHAUSTED (0: no limit)")
      ->capture_default_str();
  app.add_option("--max-particles", cfg.max_particles,
                 "largest scene accepted, particles (0: no limit)")
      ->capture_default_str();
  app.add_option("--max-streams", cfg.max_streams, "concurrent server streams")
      ->capture_default_str();
  app.add_option("--log-level", cfg.log_level, "trace, debug, info, warn, error, critical, off")
      ->capture_default_str();
  app.add_option("--port-file", port_file, "write the bound port to this file once serving");
  app.add_option("--shutdown-timeout", cfg.shutdown_timeout,
                 "seconds to wait for runs to checkpoint on SIGTERM")
      ->capture_default_str();
  app.add_option("--max-streams-per-client", cfg.max_streams_per_client,
                 "concurrent server streams from one client address (0: no limit)")
      ->capture_default_str();
  app.add_option("--max-particle-steps", cfg.max_particle_steps,
                 "longest run accepted: particles x planned steps (0: no limit)")
      ->capture_default_str();
  app.add_option("--max-active-runs", cfg.max_active_runs,
                 "runs that are not finished, cancelled or failed, before SubmitRun is refused (0: "
                 "no limit)")
      ->capture_default_str();
  app.add_option("--max-receive-message-bytes", cfg.max_receive_message_bytes,
                 "largest request message accepted [bytes]")
      ->capture_default_str();
  app.add_option("--max-send-message-bytes", cfg.max_send_message_bytes,
                 "largest response message sent [bytes]")
      ->capture_default_str();
  app.add_option("--max-snapshot-fps", cfg.max_snapshot_fps,
                 "highest frame rate a snapshot stream may ask for [1/s]")
      ->capture_default_str();
  app.add_option("--stream-stall-timeout", cfg.stream_stall_timeout,
                 "cancel a stream whose client has taken nothing for this long [s] (0: never)")
      ->capture_default_str();
  app.add_option("--keepalive", cfg.keepalive,
                 "ping idle client connections this often, dropping those that do not answer "
                 "within 20 s, so a vanished client's streams end [s] (0: never)")
      ->capture_default_str();
  app.add_option("--tls-cert", tls_cert,
                 "server certificate chain, PEM (serve TLS; needs --tls-key)");
  app.add_option("--tls-key", tls_key, "private key of --tls-cert, PEM");
  app.add_option("--tls-client-ca", tls_client_ca,
                 "CA certificates, PEM: require client certificates signed by them");
  app.add_option("--token-file", token_file,
                 "bearer tokens, one per line: every call but health checks must carry one");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return {std::nullopt, app.exit(e), {}};
  }
  cfg.data_dir = data_dir;
  cfg.port_file = port_file;
  cfg.tls_cert = tls_cert;
  cfg.tls_key = tls_key;
  cfg.tls_client_ca = tls_client_ca;
  cfg.token_file = token_file;
  try {
    ConfigOrigin origin;
    if (!config_file.empty()) {
      // Flags given on the command line win over the file.
      std::set<std::string> keep;
      for (const char* key : kKeys)
        if (app.count(flag_of(key)) > 0) keep.insert(key);
      origin.file = config_file;
      origin.from_file = apply_config_file(config_file, keep, cfg);
    }
    finalize_config(cfg, origin);
  } catch (const ConfigError& e) {
    std::cerr << "grancyld: " << e.what() << "\n";
    return {std::nullopt, 2, e.what()};
  }
  return {cfg, 0, {}};
}

}  // namespace grancyl::server
