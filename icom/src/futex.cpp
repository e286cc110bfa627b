#include "icom/internal/futex.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <ctime>

namespace icom::internal {

// FutexScope::shared: the word may live in a segment mapped by other processes; the kernel
// keys shared futexes on the page, so different mappings meet. FutexScope::process: private
// futexes, keyed on the address (no page lookup).
void futex_wait(std::atomic<std::uint32_t>& word, std::uint32_t seen, std::chrono::nanoseconds timeout,
                FutexScope scope) noexcept {
  timespec relative{};
  relative.tv_sec = static_cast<time_t>(timeout.count() / 1'000'000'000);
  relative.tv_nsec = static_cast<long>(timeout.count() % 1'000'000'000);
  const int op = scope == FutexScope::shared ? FUTEX_WAIT : FUTEX_WAIT_PRIVATE;
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), op, seen, &relative, nullptr, 0);
}

void futex_wait_until(std::atomic<std::uint32_t>& word, std::uint32_t seen,
                      std::chrono::steady_clock::time_point deadline, FutexScope scope) noexcept {
  static_assert(std::chrono::steady_clock::is_steady);  // CLOCK_MONOTONIC
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline.time_since_epoch()).count();
  const timespec absolute{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  const int op = scope == FutexScope::shared ? FUTEX_WAIT_BITSET : FUTEX_WAIT_BITSET_PRIVATE;
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), op, seen, &absolute, nullptr,
          FUTEX_BITSET_MATCH_ANY);
}

void futex_wake(std::atomic<std::uint32_t>& word, FutexScope scope, int count) noexcept {
  const int op = scope == FutexScope::shared ? FUTEX_WAKE : FUTEX_WAKE_PRIVATE;
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), op, count, nullptr, nullptr, 0);
}

}  // namespace icom::internal
