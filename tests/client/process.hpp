// Running grancyl-client and grancyld as child processes in tests.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

namespace grancyl::test {

struct ProcessResult {
  int exit_code = -1;  // 128 + signal if killed by one
  bool timed_out = false;
  std::string out, err;
};

// Runs argv[0] with the arguments, stdin from /dev/null, and waits for it (killing it after
// `timeout`).
ProcessResult run_process(const std::vector<std::string>& argv,
                          std::chrono::milliseconds timeout = std::chrono::seconds(60));

// A child left running in the background; its output goes to files in `dir`.
class BackgroundProcess {
 public:
  BackgroundProcess(const std::vector<std::string>& argv, const std::filesystem::path& dir,
                    const std::string& tag);
  ~BackgroundProcess();  // SIGKILL if still running
  BackgroundProcess(const BackgroundProcess&) = delete;
  BackgroundProcess& operator=(const BackgroundProcess&) = delete;

  void signal(int sig) const;
  // Exit code after waiting up to `timeout`; -1 if still running then.
  int wait(std::chrono::milliseconds timeout);
  std::string out() const;
  std::string err() const;
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int status_ = -1;
  bool reaped_ = false;
  std::filesystem::path out_, err_;
};

std::string read_text(const std::filesystem::path& file);

}  // namespace grancyl::test
