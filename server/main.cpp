// grancyld: serves grancyl.v1.Grancyl (plus grpc.health.v1 and server reflection) and runs the
// simulations it is given on worker threads. SIGTERM, SIGINT, and SIGHUP unless ignored (as
// under nohup): every running run pauses with a checkpoint and is marked interrupted, then the
// daemon exits 0; the next start resumes them.
#include <fcntl.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <unistd.h>

#include <condition_variable>
#include <csignal>
#include <fstream>
#include <mutex>
#include <thread>

#include "auth.hpp"
#include "config.hpp"
#include "grpc/health/v1/health.pb.h"
#include "grpc_service.hpp"
#if GRANCYL_OWN_REFLECTION_V1
#include "reflection_v1.hpp"
#endif
#include "run_manager.hpp"
#include "run_registry.hpp"

namespace {

using grancyl::server::ServerConfig;

// Holds an exclusive lock on <data-dir>/grancyld.lock for the life of the process, so two
// daemons never share a registry. The kernel drops it when the process dies, kill -9 included.
class DataDirLock {
 public:
  explicit DataDirLock(const std::filesystem::path& dir) {
    const std::string path = (dir / "grancyld.lock").string();
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error("cannot open " + path);
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0)
      throw std::runtime_error("another grancyld is using " + dir.string());
  }
  ~DataDirLock() { ::close(fd_); }
  DataDirLock(const DataDirLock&) = delete;
  DataDirLock& operator=(const DataDirLock&) = delete;

 private:
  int fd_ = -1;
};

void write_port_file(const std::filesystem::path& file, int port) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << port << "\n";
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, file);
}

int serve(const ServerConfig& cfg, sigset_t& signals) {
  namespace gs = grancyl::server;
  // Absolute from here on: the engine names its files by the paths it is given, and the
  // artifact names in events and RunInfo are taken relative to the run directory (a relative
  // data_dir, the default, gave "grancyl-data/runs/ID/checkpoints/..." instead).
  const std::filesystem::path data_dir = std::filesystem::absolute(cfg.data_dir);
  std::filesystem::create_directories(data_dir / "runs");
  DataDirLock lock(data_dir);
  gs::RunRegistry registry(data_dir / "registry.sqlite3");

  gs::ManagerOptions mo;
  mo.data_dir = data_dir;
  mo.max_concurrent_runs = cfg.max_concurrent_runs;
  mo.threads_per_run = cfg.threads_per_run;
  mo.max_queued_runs = cfg.max_queued_runs;
  mo.max_particles = cfg.max_particles;
  mo.max_particle_steps = cfg.max_particle_steps;
  mo.max_active_runs = cfg.max_active_runs;

  // Access control first: a bad certificate or token file stops the daemon before it serves.
  std::shared_ptr<gs::TokenAuth> auth;
  if (!cfg.token_file.empty()) auth = gs::TokenAuth::from_file(cfg.token_file);
  const std::shared_ptr<grpc::ServerCredentials> creds =
      gs::server_credentials({cfg.tls_cert, cfg.tls_key, cfg.tls_client_ca});
  const bool loopback = cfg.listen.starts_with("127.") || cfg.listen.starts_with("localhost:") ||
                        cfg.listen.starts_with("[::1]:");
  if (!loopback && cfg.tls_cert.empty())
    spdlog::warn(
        "serving plaintext on {}: anyone on the network can read the traffic{}", cfg.listen,
        auth ? " and the bearer tokens" : " and control every run (see --tls-cert, --token-file)");

  // Recovered only once the port is served: a daemon that cannot listen (the port taken, and
  // systemd restarting it every few seconds) must not resume, checkpoint and interrupt every
  // run on each attempt.
  gs::RunManager manager(registry, mo);

  gs::ServiceOptions so;
  so.runs_dir = data_dir / "runs";
  so.max_streams = cfg.max_streams;
  so.max_streams_per_client = cfg.max_streams_per_client;
  so.max_frames_per_second = cfg.max_snapshot_fps;
  so.max_send_message_bytes = cfg.max_send_message_bytes;
  so.stream_stall_timeout =
      std::chrono::milliseconds(static_cast<long long>(cfg.stream_stall_timeout * 1000));
  so.auth = auth;
  gs::GrancylService service(manager, so);

  grpc::EnableDefaultHealthCheckService(true);
  // gRPC's default health service answers grpc.health.v1.Health without our generated code, so
  // nothing would pull health.pb.cc out of the static library; naming one of its types links it,
  // and with it the descriptor that reflection serves (grpcurl describes and calls from that).
  (void)grpc::health::v1::HealthCheckRequest::descriptor();
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();  // v1alpha (and v1 from gRPC 1.60)
#if GRANCYL_OWN_REFLECTION_V1
  gs::ReflectionV1Service reflection_v1(
      {grancyl::v1::Grancyl::service_full_name(), "grpc.health.v1.Health",
       grpc::reflection::v1::ServerReflection::service_full_name(),
       "grpc.reflection.v1alpha.ServerReflection"},
      auth);
#endif
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(cfg.listen, creds, &port);
  // gRPC sets SO_REUSEPORT by default, so a second daemon on a port in use would start and
  // share it, the kernel handing each connection to either: refuse the port instead.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.RegisterService(&service);
#if GRANCYL_OWN_REFLECTION_V1
  builder.RegisterService(&reflection_v1);
#endif
  builder.SetMaxReceiveMessageSize(cfg.max_receive_message_bytes);  // scenes with particle lists
  builder.SetMaxSendMessageSize(cfg.max_send_message_bytes);
  if (cfg.keepalive > 0) {
    // A client gone without closing (laptop shut, NAT timeout) never cancels its streams, and
    // an idle run writes nothing that could fail: pings find it, and free its stream slots.
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, static_cast<int>(cfg.keepalive * 1000));
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 20'000);
    builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);  // idle streams too
    // Clients may ping as well (every 10 s at most), with or without calls.
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
    builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10'000);
  }
  if (auth) {
    std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>>
        interceptors;
    interceptors.push_back(std::make_unique<gs::AuthInterceptorFactory>(auth));
    builder.experimental().SetInterceptorCreators(std::move(interceptors));
  }
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    spdlog::critical(
        "cannot listen on {}: {}", cfg.listen,
        cfg.tls_cert.empty()
            ? "in use by another program (another grancyld?), or not an address of this host"
            : "in use, not an address of this host, or --tls-cert / --tls-key not a valid PEM "
              "pair");
    return 1;
  }
  server->GetHealthCheckService()->SetServingStatus(false);
  server->GetHealthCheckService()->SetServingStatus(grancyl::v1::Grancyl::service_full_name(),
                                                    false);
  manager.recover();
  server->GetHealthCheckService()->SetServingStatus(true);
  server->GetHealthCheckService()->SetServingStatus(grancyl::v1::Grancyl::service_full_name(),
                                                    true);
  // Port 0 asks the system for one: show the address as clients must dial it.
  std::string listening = cfg.listen;
  if (listening.ends_with(":0")) listening.replace(listening.size() - 1, 1, std::to_string(port));
  spdlog::info(
      "grancyld listening on {} (port {}, {}{}), data in {}, {} concurrent run(s) x {} thread(s)",
      listening, port, cfg.tls_cert.empty() ? "plaintext" : "TLS",
      cfg.tls_client_ca.empty() ? "" : " with client certificates", data_dir.string(),
      cfg.max_concurrent_runs, cfg.threads_per_run);
  if (auth)
    spdlog::info("bearer tokens required ({} accepted); health checks need none", auth->size());
  // Last: whoever waits for the port file finds the lines above in the log.
  if (!cfg.port_file.empty()) write_port_file(cfg.port_file, port);

  int sig = 0;
  sigwait(&signals, &sig);
  spdlog::info("received {}: checkpointing and pausing running runs", strsignal(sig));
  server->GetHealthCheckService()->SetServingStatus(false);

  // Watchdog: a run that does not reach a step boundary in time must not keep the daemon
  // alive forever; its newest periodic checkpoint still resumes it.
  std::mutex mu;
  std::condition_variable cv;
  bool done = false;
  std::thread watchdog([&] {
    std::unique_lock lk(mu);
    if (!cv.wait_for(lk, std::chrono::duration<double>(cfg.shutdown_timeout),
                     [&] { return done; })) {
      spdlog::critical("runs did not pause within {} s; exiting without waiting",
                       cfg.shutdown_timeout);
      std::_Exit(1);
    }
  });
  manager.shutdown();
  {
    std::lock_guard lk(mu);
    done = true;
  }
  cv.notify_all();
  watchdog.join();
  // Streams kept reporting while the runs paused (their INTERRUPTED states and events); they
  // notice closed() within their poll period (250 ms) and end themselves; calls still open
  // after this are cancelled.
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(500));
  spdlog::info("grancyld stopped");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // A log piped into a reader that a signal ended too (`grancyld | tee log`) must not kill the
  // daemon before its runs have checkpointed.
  std::signal(SIGPIPE, SIG_IGN);
  // Block the shutdown signals before any thread exists, so that only sigwait() receives them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  // A closed terminal too (grancyld started by hand), unless nohup asked it to outlive one.
  struct sigaction hup {};
  if (sigaction(SIGHUP, nullptr, &hup) == 0 && hup.sa_handler != SIG_IGN)
    sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  grancyl::server::CommandLine cl = grancyl::server::parse_command_line(argc, argv);
  if (!cl.config) return cl.exit_code;
  const ServerConfig& cfg = *cl.config;
  spdlog::set_default_logger(spdlog::stderr_color_mt("grancyld"));
  spdlog::set_level(spdlog::level::from_str(cfg.log_level));
  try {
    return serve(cfg, signals);
  } catch (const std::exception& e) {
    spdlog::critical("{}", e.what());
    return 1;
  }
}
