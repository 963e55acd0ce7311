#include "stop_signals.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

namespace grancyl::app {

namespace {

// "\n# <signal name><text>" on stderr.
void note(int sig, const char* text) {
  const std::string line = std::string("\n# ") + strsignal(sig) + text;
  [[maybe_unused]] const auto n = write(STDERR_FILENO, line.data(), line.size());
}

[[noreturn]] void die_of(int sig) {
  std::signal(sig, SIG_DFL);
  sigset_t one;
  sigemptyset(&one);
  sigaddset(&one, sig);
  pthread_sigmask(SIG_UNBLOCK, &one, nullptr);
  std::raise(sig);
  std::_Exit(128 + sig);  // not reached: the default action of all three ends the process
}

}  // namespace

StopSignals::StopSignals() {
  sigemptyset(&set_);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction now {};
    // Under nohup SIGHUP stays ignored: the user asked the run to outlive the terminal.
    if (sig == SIGHUP && sigaction(sig, nullptr, &now) == 0 && now.sa_handler == SIG_IGN) continue;
    sigaddset(&set_, sig);
  }
  std::signal(SIGPIPE, SIG_IGN);
  pthread_sigmask(SIG_BLOCK, &set_, nullptr);
  waiter_ = std::thread([this] { wait_for_signals(); });
}

StopSignals::~StopSignals() {
  done_ = true;
  waiter_.join();
}

void StopSignals::watch(RunDriver& driver) {
  std::lock_guard lock(mu_);
  driver_ = &driver;
}

void StopSignals::run_over() {
  std::lock_guard lock(mu_);
  driver_ = nullptr;
  over_ = true;
}

void StopSignals::wait_for_signals() {
  const timespec tick{0, 100'000'000};  // how soon the destructor's done_ is seen
  while (!done_) {
    const int sig = sigtimedwait(&set_, nullptr, &tick);
    if (sig <= 0) continue;  // the tick, or EINTR
    std::lock_guard lock(mu_);
    if (received_ != 0 || (!driver_ && !over_)) {
      // At once: write(2) alone, no stdio, whose lock a thread stuck on a full pipe may hold.
      if (received_ != 0) note(sig, ": again, stopping at once\n");
      die_of(sig);
    }
    received_ = sig;
    if (over_) continue;  // the run is over: end_as_signalled() takes it from here
    note(sig,
         ": pausing, writing a checkpoint (signal again to stop at once, losing what follows "
         "the last checkpoint)\n");
    driver_->request_pause();
  }
}

void StopSignals::end_as_signalled() const {
  std::fflush(stdout);
  std::fflush(stderr);
  die_of(received_ != 0 ? received_.load() : SIGTERM);
}

}  // namespace grancyl::app
