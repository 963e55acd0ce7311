// Starts a real grancyld process for the integration tests: loopback only, port chosen by the
// daemon (--listen 127.0.0.1:0, read back from --port-file), its own data directory, output
// in <dir>/grancyld-<n>.log.
#pragma once

#include <grpcpp/grpcpp.h>
#include <sys/types.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace grancyl::test {

// A fresh directory under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

class Daemon {
 public:
  // Starts grancyld with --data-dir data_dir plus `args`, waits until it serves (health check
  // over `creds`; plaintext if null). A non-empty `launcher` runs it through that command
  // (e.g. setpriv ... --), looked up in PATH.
  Daemon(const std::filesystem::path& data_dir, std::vector<std::string> args = {},
         std::shared_ptr<grpc::ChannelCredentials> creds = nullptr,
         std::vector<std::string> launcher = {});
  ~Daemon();  // SIGTERM and wait, if still running
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  pid_t pid() const { return pid_; }
  std::shared_ptr<grpc::Channel> channel() const { return channel_; }
  void kill9();                      // SIGKILL and reap
  int terminate(int sig = SIGTERM);  // signal, wait; the exit status (-1: killed by a signal)
  std::string log() const;           // the daemon's output so far
  const std::filesystem::path& log_file() const { return log_file_; }
  long rss_kib() const;        // resident set size from /proc (-1 if unknown)
  double cpu_seconds() const;  // user + system CPU time so far, all threads (-1 if unknown)

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::filesystem::path log_file_;
  std::shared_ptr<grpc::Channel> channel_;
};

// Runs grancyld with `args` (nothing added) until it exits, at most `seconds`. Returns the
// exit status (-1: killed or timed out) and its output in `log`.
int run_grancyld_to_exit(const std::vector<std::string>& args, std::string& log,
                         double seconds = 30);

// A client context whose deadline is `seconds` from now.
std::unique_ptr<grpc::ClientContext> context(double seconds = 10);

}  // namespace grancyl::test
