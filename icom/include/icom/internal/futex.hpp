#pragma once
/// @file futex.hpp
/// @brief Internal: the futex calls of icom's waits and locks (icom/src/channel/wait.hpp) and of
/// compage's instance sleep, defined once in libicom.
///
/// Not part of the stable API: installed because compage, built on icom, sleeps on a futex too.

#include <atomic>
#include <chrono>
#include <climits>
#include <cstdint>

namespace icom::internal {

/// Where a futex word lives: in memory other processes may map (a shm segment: shared
/// futexes, keyed on the page) or only in this process (private futexes: no page lookup per
/// wait and wake).
enum class FutexScope { shared, process };

/// Sleeps while `word` holds `seen`, for at most `timeout`; returns at once when it does not.
/// Spurious returns are allowed: the caller checks the word again.
void futex_wait(std::atomic<std::uint32_t>& word, std::uint32_t seen, std::chrono::nanoseconds timeout,
                FutexScope scope) noexcept;

/// As futex_wait() until `deadline`, an absolute CLOCK_MONOTONIC time (the steady clock's):
/// the kernel's timer, so a periodic wake-up has clock_nanosleep's precision.
void futex_wait_until(std::atomic<std::uint32_t>& word, std::uint32_t seen,
                      std::chrono::steady_clock::time_point deadline, FutexScope scope) noexcept;

/// Wakes up to `count` sleepers on `word`.
void futex_wake(std::atomic<std::uint32_t>& word, FutexScope scope, int count = INT_MAX) noexcept;

}  // namespace icom::internal
