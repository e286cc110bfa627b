#pragma once
// Turns SIGINT/SIGTERM into an orderly System::request_stop() from a normal thread.

#include <pthread.h>

#include <atomic>
#include <functional>
#include <thread>

namespace compage::cli {

/// Blocks SIGINT and SIGTERM in the calling thread (so every thread started afterwards
/// inherits the mask) and waits for them in a thread of its own. The first signal calls
/// `on_signal`; a second one ends the process at once with 128 + signal.
/// Thread-safety: construct and destroy from the main thread.
class SignalWaiter {
 public:
  explicit SignalWaiter(std::function<void(int)> on_signal);
  ~SignalWaiter();
  SignalWaiter(const SignalWaiter&) = delete;
  SignalWaiter& operator=(const SignalWaiter&) = delete;

 private:
  std::function<void(int)> on_signal_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

}  // namespace compage::cli
