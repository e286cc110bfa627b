#include "signal_waiter.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstring>

namespace compage::runtime {
namespace {
sigset_t waited_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR1);  // internal: wakes the waiter when the system ends by itself
  return set;
}
}  // namespace

bool exits_at_once(const siginfo_t& first, const siginfo_t& second, std::chrono::nanoseconds after) noexcept {
  if (after >= duplicate_signal_grace) return true;
  if (second.si_signo != first.si_signo) return true;
  if (second.si_signo == SIGINT && second.si_code == SI_KERNEL) return true;  // Ctrl-C again
  return second.si_code != first.si_code || second.si_pid != first.si_pid;
}

void block_stop_signals() noexcept {
  const sigset_t set = waited_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

SignalWaiter::SignalWaiter(std::function<void(int)> on_signal, std::function<void()> before_exit)
    : on_signal_(std::move(on_signal)), before_exit_(std::move(before_exit)) {
  block_stop_signals();
  thread_ = std::thread([this] {
    const sigset_t waited = waited_signals();
    bool received = false;
    siginfo_t first{};
    std::chrono::steady_clock::time_point first_at{};
    while (!done_) {
      siginfo_t info{};
      if (sigwaitinfo(&waited, &info) < 0) continue;
      if (done_) break;
      const int sig = info.si_signo;
      if (sig == SIGUSR1) continue;
      if (!received) {
        received = true;
        first = info;
        first_at = std::chrono::steady_clock::now();
        on_signal_(sig);
        continue;
      }
      if (!exits_at_once(first, info, std::chrono::steady_clock::now() - first_at)) {
        const char message[] = "compage: the same stop signal again (a duplicate), still stopping in order\n";
        (void)!write(STDERR_FILENO, message, sizeof message - 1);
        continue;
      }
      const char message[] = "compage: second signal, exiting immediately\n";
      (void)!write(STDERR_FILENO, message, sizeof message - 1);
      if (before_exit_) before_exit_();
      _exit(128 + sig);
    }
  });
}

SignalWaiter::~SignalWaiter() {
  done_ = true;
  pthread_kill(thread_.native_handle(), SIGUSR1);
  thread_.join();
}

}  // namespace compage::runtime
