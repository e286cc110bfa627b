#pragma once
// PublishClock: CLOCK_MONOTONIC for publish_time_ns without a clock_gettime per publish.
//
// clock_gettime(CLOCK_MONOTONIC) goes through the vDSO's ordered TSC read (it waits for the
// instructions before it to complete) and costs ~20-80 ns on this VM, on every publish's
// critical path. Where the kernel's clocksource is the TSC (invariant and synchronised across
// CPUs, else the kernel would not use it), we read the TSC (~12 ns, unordered) and convert
// with a rate measured against CLOCK_MONOTONIC:
//  - an anchor (TSC, CLOCK_MONOTONIC) pair is re-read at least every 1 ms, and never further
//    from the last anchor than the span the rate was measured over: right after the endpoint
//    is created (the first base pair) a few publishes read the clock, then one in ~1 ms does;
//  - the rate is the span between a base pair and the newest anchor (from 10 µs at first to
//    10-20 s later), so interpolated values stay within about the pairs' reading jitter of
//    CLOCK_MONOTONIC: < 0.1 µs measured here (worst case, NTP slewing the kernel's rate by
//    500 ppm: 0.5 µs); resolution 1 ns;
//  - an anchor that disagrees with the interpolation by more than 20 µs (the TSC misbehaved)
//    restarts the calibration; until a rate is known every call reads CLOCK_MONOTONIC.
// Values are nanoseconds of CLOCK_MONOTONIC, comparable across processes (each calibrates
// against the same clock). Elsewhere (other clocksource, other CPU) it is clock_gettime.
//
// Not thread-safe: one per endpoint (publish runs on the endpoint's thread).

#include <ctime>
#include <cstdint>
#include <cstdio>
#include <cstring>

#if defined(__x86_64__)
#include <x86intrin.h>
#endif

namespace icom::internal {

__extension__ using uint128 = unsigned __int128;

class PublishClock {
 public:
  static std::int64_t monotonic_ns() noexcept {
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
  }

  static constexpr std::int64_t refresh_ns = 1'000'000;        // re-anchor at least this often
  static constexpr std::int64_t min_span_ns = 10'000;          // shortest span a rate is taken over
  static constexpr std::int64_t rebase_ns = 10'000'000'000;    // the rate's span: 10-20 s
  static constexpr std::int64_t max_error_ns = 20'000;         // beyond this: recalibrate

  // `enabled`: use the TSC (tsc_is_clocksource() by default; tests force it).
  explicit PublishClock(bool enabled = tsc_is_clocksource()) noexcept : enabled_(enabled) {
    if (enabled_) reset(read_pair());
  }

  std::int64_t now() noexcept {
#if defined(__x86_64__)
    if (enabled_) {
      const std::uint64_t elapsed = __rdtsc() - anchor_tsc_;
      // Unsigned: a TSC behind the anchor wraps to a huge value and re-anchors.
      if (elapsed < refresh_ticks_) return anchor_ns_ + static_cast<std::int64_t>((elapsed * mult_) >> shift);
      return refresh();
    }
#endif
    return monotonic_ns();
  }

  bool enabled() const noexcept { return enabled_; }
  bool calibrated() const noexcept { return mult_ != 0; }

  // True where CLOCK_MONOTONIC itself is computed from the TSC.
  static bool tsc_is_clocksource() noexcept {
#if defined(__x86_64__)
    static const bool tsc = [] {
      std::FILE* file = std::fopen("/sys/devices/system/clocksource/clocksource0/current_clocksource", "r");
      if (!file) return false;
      char name[32] = {};
      const bool ok = std::fgets(name, sizeof name, file) != nullptr && std::strncmp(name, "tsc\n", 4) == 0;
      std::fclose(file);
      return ok;
    }();
    return tsc;
#else
    return false;
#endif
  }

 private:
  static constexpr unsigned shift = 32;  // mult_: nanoseconds per tick, fixed point
  static constexpr std::uint64_t max_pair_ticks = 500;  // a clean pair: ~100-250 ns of TSC
  struct Pair {
    std::uint64_t tsc;
    std::int64_t ns;
  };

  // A (TSC, clock) pair read back to back; the TSC is the midpoint of two reads around the
  // clock's. A pair that took long (interrupted, preempted) is read again: its midpoint says
  // little about when the clock was read.
  static Pair read_pair() noexcept {
#if defined(__x86_64__)
    Pair best{0, 0};
    std::uint64_t best_width = ~0ULL;
    for (int attempt = 0; attempt < 4; ++attempt) {
      const std::uint64_t before = __rdtsc();
      const std::int64_t ns = monotonic_ns();
      const std::uint64_t after = __rdtsc();
      if (after - before < best_width) {
        best_width = after - before;
        best = {before + (after - before) / 2, ns};
      }
      if (best_width < max_pair_ticks) break;
    }
    return best;
#else
    return {0, monotonic_ns()};
#endif
  }

  void reset(Pair pair) noexcept {
    base_ = pair;
    next_base_ = Pair{0, 0};
    anchor_tsc_ = pair.tsc;
    anchor_ns_ = pair.ns;
    mult_ = 0;
    refresh_ticks_ = 0;  // every call reads the clock until a rate is known
  }

  std::int64_t interpolate(std::uint64_t tsc) const noexcept {
    const auto ticks = static_cast<uint128>(tsc - anchor_tsc_);
    return anchor_ns_ + static_cast<std::int64_t>((ticks * mult_) >> shift);
  }

  __attribute__((noinline)) std::int64_t refresh() noexcept {
    const Pair pair = read_pair();
    if (pair.tsc <= base_.tsc || pair.ns <= base_.ns) {  // TSC or clock went backwards
      reset(pair);
      return pair.ns;
    }
    if (mult_ != 0) {
      const std::int64_t error = interpolate(pair.tsc) - pair.ns;
      if (error > max_error_ns || error < -max_error_ns) {
        reset(pair);
        return pair.ns;
      }
    }
    const std::int64_t span_ns = pair.ns - base_.ns;
    if (span_ns >= min_span_ns) {
      const std::uint64_t span_ticks = pair.tsc - base_.tsc;
      const auto mult = static_cast<std::uint64_t>((static_cast<uint128>(span_ns) << shift) / span_ticks);
      if (mult != 0) {
        mult_ = mult;
        // Interpolate no further than the span the rate was measured over: the error stays
        // about the pairs' jitter while the span grows (first publishes), then <= 1 ms.
        const std::int64_t window = span_ns < refresh_ns ? span_ns : refresh_ns;
        refresh_ticks_ = static_cast<std::uint64_t>((static_cast<uint128>(window) << shift) / mult);
      }
      // The base trails by rebase_ns..2*rebase_ns: a precise rate that follows the clock's.
      if (span_ns >= 2 * rebase_ns && next_base_.ns != 0) {
        base_ = next_base_;
        next_base_ = Pair{0, 0};
      } else if (span_ns >= rebase_ns && next_base_.ns == 0) {
        next_base_ = pair;
      }
    }
    anchor_tsc_ = pair.tsc;
    anchor_ns_ = pair.ns;
    return pair.ns;
  }

  bool enabled_;
  Pair base_{0, 0};
  Pair next_base_{0, 0};
  std::uint64_t anchor_tsc_ = 0;
  std::int64_t anchor_ns_ = 0;
  std::uint64_t mult_ = 0;
  std::uint64_t refresh_ticks_ = 0;
};

}  // namespace icom::internal
