// Starts a real grancyld process for the integration tests: loopback only, port chosen by the
// daemon (--listen 127.0.0.1:0, read back from --port-file), its own data directory, output
// in <dir>/grancyld-<n>.log.
#pragma once

#include <grpcpp/grpcpp.h>
#include <sys/types.h>

#include <chrono>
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
  // Starts grancyld with --data-dir data_dir plus `args`, waits until it serves (health check).
  Daemon(const std::filesystem::path& data_dir, std::vector<std::string> args = {});
  ~Daemon();  // SIGTERM and wait, if still running
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  int port() const { return port_; }
  std::shared_ptr<grpc::Channel> channel() const { return channel_; }
  void kill9();             // SIGKILL and reap
  int terminate();          // SIGTERM, wait; the exit status (-1: killed by a signal)
  std::string log() const;  // the daemon's output so far

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::filesystem::path log_file_;
  std::shared_ptr<grpc::Channel> channel_;
};

// A client context whose deadline is `seconds` from now.
std::unique_ptr<grpc::ClientContext> context(double seconds = 10);

}  // namespace grancyl::test
