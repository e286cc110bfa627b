#pragma once
// Floors for the messaging benchmarks: the cheapest possible hand-off of an index between two
// threads or two processes (futex wake-up or busy polling), and the cost of copying a payload.
// Anything icom adds is measured against these, in the same run.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace bench {

enum class Wake { futex, spin };

struct Latency {
  std::uint64_t samples = 0;
  double median_ns = 0;
  double p99_ns = 0;
};

/// Summarises one-way latencies (nanoseconds).
Latency summarise(std::vector<std::int64_t> samples);

/// One-way latency of handing an index from one thread to another (ping-pong, so no queueing).
/// `pin`: sender on CPU 0, receiver on the last CPU.
Latency thread_handoff(Wake wake, int iterations, bool pin = true);

/// The same between two processes through a MAP_SHARED page (shared futexes).
Latency process_handoff(Wake wake, int iterations, bool pin = true);

/// Messages per second of a raw stream of indices through a ring of `depth` (the writer waits
/// while `depth` are untaken, the reader takes them one at a time), between two threads or
/// (`processes`) two processes through a MAP_SHARED page, both busy-polling: the most any
/// queue of that depth can move, whatever it carries.
double stream_rate(bool processes, int count, std::uint32_t depth, bool pin = true);

/// Time to memcpy `bytes` into a buffer that is not in cache (what a deep copy costs).
Latency memcpy_cost(std::size_t bytes, int iterations);

/// Pins the calling thread to one CPU (best effort).
void pin_to_cpu(int cpu);

}  // namespace bench
