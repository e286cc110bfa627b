#include "signal_waiter.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

namespace compage::cli {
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

SignalWaiter::SignalWaiter(std::function<void(int)> on_signal) : on_signal_(std::move(on_signal)) {
  const sigset_t set = waited_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this] {
    const sigset_t waited = waited_signals();
    int received = 0;
    while (!done_) {
      int sig = 0;
      if (sigwait(&waited, &sig) != 0) continue;
      if (done_) break;
      if (sig == SIGUSR1) continue;
      if (++received == 1) {
        on_signal_(sig);
      } else {
        const char message[] = "compage: second signal, exiting immediately\n";
        (void)!write(STDERR_FILENO, message, sizeof message - 1);
        _exit(128 + sig);
      }
    }
  });
}

SignalWaiter::~SignalWaiter() {
  done_ = true;
  pthread_kill(thread_.native_handle(), SIGUSR1);
  thread_.join();
}

}  // namespace compage::cli
