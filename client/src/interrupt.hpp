// Ctrl-C (SIGINT) and SIGTERM. install() must run first in main(), before any thread exists:
// it blocks both signals in every thread and waits for them on a thread of its own. Outside
// an InterruptScope a signal ends the process (status 128 + signal); inside one it calls the
// scope's action instead (typically ClientContext::TryCancel), so a command can stop
// following a stream and finish cleanly, leaving the run on the server untouched.
#pragma once

#include <functional>

namespace grancyl::client {

void install_interrupt_handling();

class InterruptScope {
 public:
  explicit InterruptScope(std::function<void()> on_interrupt);
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

  bool interrupted() const;
};

}  // namespace grancyl::client
