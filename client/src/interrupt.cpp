#include "interrupt.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <thread>

namespace grancyl::client {
namespace {

std::mutex g_mutex;
std::function<void()> g_action;  // guarded by g_mutex
std::atomic<bool> g_interrupted{false};

sigset_t handled_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

void wait_for_signals() {
  const sigset_t set = handled_signals();
  for (;;) {
    int sig = 0;
    if (sigwait(&set, &sig) != 0) continue;
    std::lock_guard lock(g_mutex);
    if (!g_action) {
      static constexpr char kNewline = '\n';
      [[maybe_unused]] auto n = ::write(STDERR_FILENO, &kNewline, 1);
      std::_Exit(128 + sig);
    }
    g_interrupted = true;
    g_action();
  }
}

}  // namespace

void install_interrupt_handling() {
  const sigset_t set = handled_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread(wait_for_signals).detach();
}

InterruptScope::InterruptScope(std::function<void()> on_interrupt) {
  std::lock_guard lock(g_mutex);
  g_interrupted = false;
  g_action = std::move(on_interrupt);
}

InterruptScope::~InterruptScope() {
  std::lock_guard lock(g_mutex);
  g_action = nullptr;
}

bool InterruptScope::interrupted() const {
  return g_interrupted;
}

}  // namespace grancyl::client
