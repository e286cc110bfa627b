#pragma once
// Waiting for a 32-bit word in (possibly shared) memory to change: futex, spin, or both.

#include <atomic>
#include <chrono>
#include <cstdint>

#include "icom/topic_options.hpp"

namespace icom::internal {

enum class WaitOutcome { changed, timeout, slice, stopped };

// Where the word lives: in memory other processes may map (a shm segment: shared futexes, keyed
// on the page) or only in this process (private futexes: no page lookup per wait and wake).
enum class FutexScope { shared, process };

// Returns when `word` no longer holds `seen` (changed; spurious returns are allowed), at
// `deadline` (timeout), at `slice_end` (slice: the caller does housekeeping and waits
// again) or when `stop` is set. `waiters` counts sleepers so wakers can skip the syscall.
__attribute__((visibility("hidden"))) WaitOutcome wait_for_change(std::atomic<std::uint32_t>& word, std::atomic<std::uint32_t>& waiters,
                            std::uint32_t seen, std::chrono::steady_clock::time_point deadline,
                            std::chrono::steady_clock::time_point slice_end, WaitStrategy strategy,
                            const std::atomic<bool>& stop, FutexScope scope = FutexScope::shared) noexcept;

// Bumps `word` and wakes every sleeper on it (in any process, for FutexScope::shared).
__attribute__((visibility("hidden"))) void bump_and_wake(std::atomic<std::uint32_t>& word, std::atomic<std::uint32_t>& waiters,
                                                         FutexScope scope = FutexScope::shared) noexcept;
// Wakes sleepers after the caller bumped `word` (under its lock).
__attribute__((visibility("hidden"))) void wake_waiters(std::atomic<std::uint32_t>& word, std::atomic<std::uint32_t>& waiters,
                                                        FutexScope scope = FutexScope::shared) noexcept;

}  // namespace icom::internal
