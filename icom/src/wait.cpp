#include "wait.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <climits>
#include <ctime>
#include <thread>

namespace icom::internal {
namespace {

using Clock = std::chrono::steady_clock;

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

void futex_wake(std::atomic<std::uint32_t>& word, FutexScope scope) noexcept {
  const int op = scope == FutexScope::shared ? FUTEX_WAKE : FUTEX_WAKE_PRIVATE;
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), op, INT_MAX, nullptr, nullptr, 0);
}

inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// spin_then_block spins about this long before sleeping: longer than a hand-off between
// two running cores (~100 ns), much shorter than a scheduler wake-up (~20 µs here).
constexpr auto spin_budget = std::chrono::microseconds(50);

}  // namespace

WaitOutcome wait_for_change(std::atomic<std::uint32_t>& word, std::atomic<std::uint32_t>& waiters,
                            std::uint32_t seen, Clock::time_point deadline, Clock::time_point slice_end,
                            WaitStrategy strategy, const std::atomic<bool>& stop, FutexScope scope) noexcept {
  auto now = Clock::now();
  if (strategy != WaitStrategy::block) {
    const auto spin_end = strategy == WaitStrategy::busy_poll ? Clock::time_point::max() : now + spin_budget;
    for (unsigned i = 1;; ++i) {
      if (word.load(std::memory_order_acquire) != seen) return WaitOutcome::changed;
      if (stop.load(std::memory_order_relaxed)) return WaitOutcome::stopped;
      if ((i & 63u) == 0) {  // reading the clock costs more than a pause
        now = Clock::now();
        if (now >= deadline) return WaitOutcome::timeout;
        if (now >= slice_end) return WaitOutcome::slice;
        if (now >= spin_end) break;
      }
      cpu_relax();
    }
  }
  if (now >= deadline) return WaitOutcome::timeout;
  if (now >= slice_end) return WaitOutcome::slice;
  if (stop.load(std::memory_order_relaxed)) return WaitOutcome::stopped;
  const auto until = deadline < slice_end ? deadline : slice_end;
  waiters.fetch_add(1, std::memory_order_seq_cst);
  if (word.load(std::memory_order_seq_cst) == seen) futex_wait(word, seen, until - now, scope);
  waiters.fetch_sub(1, std::memory_order_seq_cst);
  if (word.load(std::memory_order_acquire) != seen) return WaitOutcome::changed;
  if (stop.load(std::memory_order_relaxed)) return WaitOutcome::stopped;
  now = Clock::now();
  if (now >= deadline) return WaitOutcome::timeout;
  return now >= slice_end ? WaitOutcome::slice : WaitOutcome::changed;
}

void wake_waiters(std::atomic<std::uint32_t>& word, std::atomic<std::uint32_t>& waiters, FutexScope scope) noexcept {
  if (waiters.load(std::memory_order_seq_cst) != 0) futex_wake(word, scope);
}

void bump_and_wake(std::atomic<std::uint32_t>& word, std::atomic<std::uint32_t>& waiters, FutexScope scope) noexcept {
  word.fetch_add(1, std::memory_order_seq_cst);
  wake_waiters(word, waiters, scope);
}

}  // namespace icom::internal
