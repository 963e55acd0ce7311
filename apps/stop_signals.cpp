#include "stop_signals.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

namespace grancyl::app {

namespace {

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

void StopSignals::watch(RunDriver* driver) {
  std::lock_guard lock(mu_);
  driver_ = driver;
}

void StopSignals::wait_for_signals() {
  const timespec tick{0, 100'000'000};  // how soon the destructor's done_ is seen
  while (!done_) {
    const int sig = sigtimedwait(&set_, nullptr, &tick);
    if (sig <= 0) continue;  // the tick, or EINTR
    std::lock_guard lock(mu_);
    if (!driver_ || received_ != 0) {
      if (received_ != 0) std::fprintf(stderr, "\n# %s again: stopping at once\n", strsignal(sig));
      std::fflush(stdout);
      die_of(sig);
    }
    received_ = sig;
    std::fprintf(stderr,
                 "\n# %s: pausing, writing a checkpoint (signal again to stop at once, losing "
                 "what follows the last checkpoint)\n",
                 strsignal(sig));
    driver_->request_pause();
  }
}

void StopSignals::end_as_signalled() const {
  std::fflush(stdout);
  std::fflush(stderr);
  die_of(received_ != 0 ? received_.load() : SIGTERM);
}

}  // namespace grancyl::app
