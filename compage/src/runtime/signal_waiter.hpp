#pragma once
// Turns SIGINT/SIGTERM into an orderly System::request_stop() from a normal thread.

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <thread>

namespace compage::runtime {

/// How long after the first stop signal a second one from the same sender counts as the same
/// request delivered twice (timeout(1), systemd and container runtimes signal a process and
/// then its process group): it is ignored, and the orderly stop goes on.
inline constexpr std::chrono::milliseconds duplicate_signal_grace{1000};

/// Whether `second`, arriving `after` the first stop signal `first`, asks to exit at once
/// (rather than being the first one delivered again): a later one, a different signal, one
/// from another sender, or a SIGINT from the terminal (the kernel's: a second Ctrl-C).
bool exits_at_once(const siginfo_t& first, const siginfo_t& second, std::chrono::nanoseconds after) noexcept;

/// Blocks SIGINT and SIGTERM in the calling thread, so that every thread started afterwards
/// (by compage, or by a library a plugin pulls in while it is opened) inherits the mask and the
/// signals reach the waiter only. Idempotent.
void block_stop_signals() noexcept;

/// Blocks SIGINT and SIGTERM in the calling thread (so every thread started afterwards
/// inherits the mask) and waits for them in a thread of its own. The first signal calls
/// `on_signal`; a second one that exits_at_once() calls `before_exit` (remove what the run
/// created: it ends without destructors) and ends the process with 128 + signal.
/// Thread-safety: construct and destroy from the main thread.
class SignalWaiter {
 public:
  explicit SignalWaiter(std::function<void(int)> on_signal, std::function<void()> before_exit = {});
  ~SignalWaiter();
  SignalWaiter(const SignalWaiter&) = delete;
  SignalWaiter& operator=(const SignalWaiter&) = delete;

 private:
  std::function<void(int)> on_signal_;
  std::function<void()> before_exit_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

}  // namespace compage::runtime
