#pragma once
// Waiting for a 32-bit word in (possibly shared) memory to change: futex, spin, or both; and
// the futex lock word of a segment.

#include <atomic>
#include <chrono>
#include <cstdint>

#include "icom/internal/futex.hpp"  // FutexScope and the futex calls
#include "icom/topic_options.hpp"

namespace icom::internal {

enum class WaitOutcome { changed, timeout, slice, stopped };

// Returns when `word` no longer holds `seen` (changed; spurious returns are allowed), at
// `deadline` (timeout), at `slice_end` (slice: the caller does housekeeping and waits
// again) or when `stop` is set. `waiters` counts sleepers so wakers can skip the syscall.
__attribute__((visibility("hidden"))) WaitOutcome wait_for_change(
    std::atomic<std::uint32_t>& word, std::atomic<std::uint32_t>& waiters, std::uint32_t seen,
    std::chrono::steady_clock::time_point deadline, std::chrono::steady_clock::time_point slice_end,
    WaitStrategy strategy, const std::atomic<bool>& stop, FutexScope scope = FutexScope::shared) noexcept;

// Bumps `word` and wakes every sleeper on it (in any process, for FutexScope::shared).
__attribute__((visibility("hidden"))) void bump_and_wake(std::atomic<std::uint32_t>& word,
                                                         std::atomic<std::uint32_t>& waiters,
                                                         FutexScope scope = FutexScope::shared) noexcept;
// Wakes sleepers after the caller bumped `word` (under its lock).
__attribute__((visibility("hidden"))) void wake_waiters(std::atomic<std::uint32_t>& word,
                                                        std::atomic<std::uint32_t>& waiters,
                                                        FutexScope scope = FutexScope::shared) noexcept;

// A lock in one futex word that other processes may write (the segment's lock, layout.hpp):
// 0 when free, else the thread id of its holder (lock_owner_mask) plus lock_waiters_bit while
// others sleep on it. No value of the word can crash or wedge a locker: a holder that is not
// a live thread (it died inside a critical section, or the word was scribbled over) is taken
// over (LockOutcome::taken_over: the caller repairs what it protects); a live one that keeps
// it past `timeout` gives LockOutcome::timeout.
inline constexpr std::uint32_t lock_owner_mask = 0x3fffffffu;  // as FUTEX_TID_MASK
inline constexpr std::uint32_t lock_waiters_bit = 0x80000000u;
enum class LockOutcome { acquired, taken_over, timeout };
// `check_owner` false: the word is private to this process (no holder can die alone).
__attribute__((visibility("hidden"))) LockOutcome lock_word(std::atomic<std::uint32_t>& word,
                                                            std::chrono::nanoseconds timeout,
                                                            bool check_owner, FutexScope scope) noexcept;
__attribute__((visibility("hidden"))) void unlock_word(std::atomic<std::uint32_t>& word,
                                                       FutexScope scope) noexcept;
// This thread's id, as lock_word() stores it (cached; reset in a forked child).
__attribute__((visibility("hidden"))) std::uint32_t lock_owner_id() noexcept;

}  // namespace icom::internal
