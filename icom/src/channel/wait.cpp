#include "channel/wait.hpp"

#include <pthread.h>
#include <unistd.h>

#include <thread>

#include "process_identity.hpp"

namespace icom::internal {
namespace {

using Clock = std::chrono::steady_clock;

// lock_owner_id(): gettid() once per thread; a forked child (whose only thread inherited the
// parent thread's cache) reads it again.
thread_local std::uint32_t cached_thread_id = 0;
void forget_thread_id() noexcept {
  cached_thread_id = 0;
}
[[maybe_unused]] const int fork_handler = ::pthread_atfork(nullptr, nullptr, forget_thread_id);

inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// A lock holder's critical section is a few hundred nanoseconds: a locker spins about this
// many pauses before it sleeps, and checks that the holder is alive after this long (then
// every lock_check_interval).
constexpr int lock_spins = 200;
constexpr auto lock_first_check = std::chrono::milliseconds(1);
constexpr auto lock_check_interval = std::chrono::milliseconds(10);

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

void wake_waiters(std::atomic<std::uint32_t>& word, std::atomic<std::uint32_t>& waiters,
                  FutexScope scope) noexcept {
  if (waiters.load(std::memory_order_seq_cst) != 0) futex_wake(word, scope);
}

void bump_and_wake(std::atomic<std::uint32_t>& word, std::atomic<std::uint32_t>& waiters,
                   FutexScope scope) noexcept {
  word.fetch_add(1, std::memory_order_seq_cst);
  wake_waiters(word, waiters, scope);
}

std::uint32_t lock_owner_id() noexcept {
  if (cached_thread_id == 0) cached_thread_id = static_cast<std::uint32_t>(::gettid()) & lock_owner_mask;
  return cached_thread_id;
}

LockOutcome lock_word(std::atomic<std::uint32_t>& word, std::chrono::nanoseconds timeout, bool check_owner,
                      FutexScope scope) noexcept {
  const std::uint32_t self = lock_owner_id();
  std::uint32_t seen = 0;
  if (word.compare_exchange_strong(seen, self, std::memory_order_acquire, std::memory_order_relaxed))
    return LockOutcome::acquired;
  for (int i = 0; i < lock_spins; ++i) {
    cpu_relax();
    seen = word.load(std::memory_order_relaxed);
    if (seen == 0 &&
        word.compare_exchange_weak(seen, self, std::memory_order_acquire, std::memory_order_relaxed))
      return LockOutcome::acquired;
  }
  // Slow path. Whoever sleeps marks the word (lock_waiters_bit) so the holder wakes one
  // sleeper at unlock; a locker that slept takes it marked (others may still sleep).
  const auto start = Clock::now();
  const auto deadline = start + timeout;
  auto next_check = start + lock_first_check;
  for (auto now = start;; now = Clock::now()) {
    seen = word.load(std::memory_order_relaxed);
    if (seen == 0) {
      if (word.compare_exchange_strong(seen, self | lock_waiters_bit, std::memory_order_acquire,
                                       std::memory_order_relaxed))
        return LockOutcome::acquired;
      continue;
    }
    if (check_owner && now >= next_check) {
      next_check = now + lock_check_interval;
      // Any value is only a thread id: one that is not a live thread cannot unlock (dead,
      // a zombie, never existed), so its lock is ours to take over, by one CAS (one winner).
      const auto owner = static_cast<pid_t>(seen & lock_owner_mask);
      if (!ProcessIdentity{owner, 0}.alive()) {
        if (word.compare_exchange_strong(seen, self | lock_waiters_bit, std::memory_order_acquire,
                                         std::memory_order_relaxed))
          return LockOutcome::taken_over;
        continue;
      }
    }
    if (now >= deadline) return LockOutcome::timeout;
    if ((seen & lock_waiters_bit) == 0) {
      if (!word.compare_exchange_strong(seen, seen | lock_waiters_bit, std::memory_order_relaxed)) continue;
      seen |= lock_waiters_bit;
    }
    const auto until = check_owner && next_check < deadline ? next_check : deadline;
    futex_wait(word, seen, until - now, scope);
  }
}

void unlock_word(std::atomic<std::uint32_t>& word, FutexScope scope) noexcept {
  if ((word.exchange(0, std::memory_order_release) & lock_waiters_bit) != 0) futex_wake(word, scope, 1);
}

}  // namespace icom::internal
