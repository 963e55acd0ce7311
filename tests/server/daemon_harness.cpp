#include "daemon_harness.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"

extern char** environ;

namespace grancyl::test {
namespace fs = std::filesystem;

namespace {
// $GRANCYLD_UNDER_TEST overrides the daemon built with the tests (long runs use a copy, so that
// a rebuild meanwhile does not pull the binary from under them).
std::string daemon_path() {
  const char* p = std::getenv("GRANCYLD_UNDER_TEST");
  return p && *p ? p : GRANCYLD_PATH;
}
}  // namespace

TempDir::TempDir() {
  std::string tmpl = (fs::temp_directory_path() / "grancyld-test-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  path_ = tmpl;
}

TempDir::~TempDir() {
  if (std::getenv("GRANCYLD_TEST_KEEP")) return;  // keep data and logs for a post-mortem
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::unique_ptr<grpc::ClientContext> context(double seconds) {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::duration_cast<std::chrono::system_clock::duration>(
                        std::chrono::duration<double>(seconds)));
  return ctx;
}

Daemon::Daemon(const fs::path& data_dir, std::vector<std::string> args,
               std::shared_ptr<grpc::ChannelCredentials> creds, std::vector<std::string> launcher) {
  static int counter = 0;  // distinct log and port files within one test process
  const int n = ++counter;
  fs::create_directories(data_dir);
  const fs::path port_file =
      data_dir.parent_path() / ("port-" + std::to_string(::getpid()) + "-" + std::to_string(n));
  fs::remove(port_file);
  log_file_ = data_dir.parent_path() / ("grancyld-" + std::to_string(n) + ".log");

  const std::string bin = daemon_path();
  std::vector<std::string> argv_s = {
      bin,           "--listen",         "127.0.0.1:0", "--data-dir", data_dir.string(),
      "--port-file", port_file.string(), "--log-level", "debug"};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  argv_s.insert(argv_s.begin(), launcher.begin(), launcher.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log_file_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  // The daemon's shutdown signals as they are by default, even when the tests themselves run
  // under nohup (SIGHUP ignored) or in the background of a script (SIGINT ignored).
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&defaults, sig);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
  const int rc = launcher.empty()
                     ? posix_spawn(&pid_, bin.c_str(), &fa, &attr, argv.data(), environ)
                     : posix_spawnp(&pid_, argv[0], &fa, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("cannot start " + bin + ": " + std::strerror(rc));

  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (port_ == 0) {
    std::ifstream in(port_file);
    if (in >> port_ && port_ > 0) break;
    port_ = 0;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error("grancyld exited during start-up:\n" + log());
    }
    if (std::chrono::steady_clock::now() > give_up) {
      kill9();
      throw std::runtime_error("grancyld did not start:\n" + log());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  channel_ = grpc::CreateChannel("127.0.0.1:" + std::to_string(port_),
                                 creds ? creds : grpc::InsecureChannelCredentials());
  auto health = grpc::health::v1::Health::NewStub(channel_);
  for (;;) {
    grpc::health::v1::HealthCheckRequest req;
    grpc::health::v1::HealthCheckResponse resp;
    auto ctx = context(2);
    if (health->Check(ctx.get(), req, &resp).ok() &&
        resp.status() == grpc::health::v1::HealthCheckResponse::SERVING)
      break;
    if (std::chrono::steady_clock::now() > give_up) {
      kill9();
      throw std::runtime_error("grancyld is not serving:\n" + log());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

Daemon::~Daemon() {
  if (pid_ > 0) terminate();
}

void Daemon::kill9() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

int Daemon::terminate(int sig) {
  if (pid_ <= 0) return -1;
  ::kill(pid_, sig);
  int status = 0;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (::waitpid(pid_, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > give_up) {
      kill9();
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

long Daemon::rss_kib() const {
  if (pid_ <= 0) return -1;
  std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

double Daemon::cpu_seconds() const {
  if (pid_ <= 0) return -1;
  std::ifstream in("/proc/" + std::to_string(pid_) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close == std::string::npos) return -1;
  std::istringstream rest(text.substr(close + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stod(field);
    if (i == 15) stime = std::stod(field);
  }
  return (utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

int run_grancyld_to_exit(const std::vector<std::string>& args, std::string& log, double seconds) {
  static int counter = 0;
  const fs::path out = fs::temp_directory_path() / ("grancyld-exit-" + std::to_string(::getpid()) +
                                                    "-" + std::to_string(++counter) + ".log");
  const std::string bin = daemon_path();
  std::vector<std::string> argv_s = {bin};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, bin.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " + bin + ": " + std::strerror(rc));
  int status = 0;
  const auto give_up = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(seconds));
  bool exited = false;
  while (!(exited = ::waitpid(pid, &status, WNOHANG) == pid)) {
    if (std::chrono::steady_clock::now() > give_up) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!exited) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
  }
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  log = text.str();
  std::error_code ec;
  fs::remove(out, ec);
  return exited && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Daemon::log() const {
  std::ifstream in(log_file_);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace grancyl::test
