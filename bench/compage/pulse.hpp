#pragma once
// The message of the bench_compage probe plugin, and the in-process event log that the
// benchmark reads (through dlsym) when the plugin runs inside its own process.

#include <atomic>
#include <cstdint>

#include <icom/message_traits.hpp>

namespace bench_compage {

/// One pulse: who sent it (pid, group) and when its process got to each stage of start-up,
/// all CLOCK_MONOTONIC (std::chrono::steady_clock) nanoseconds, comparable across processes.
struct Pulse {
  std::int32_t pid = 0;        ///< the sending process
  std::uint32_t group = 0;     ///< the `group` parameter of the sender
  std::uint64_t index = 0;     ///< counts from 0 in each sending process
  std::int64_t loaded_ns = 0;  ///< the plugin's static initialisers ran (dlopen) in that process
  std::int64_t constructed_ns = 0;
  std::int64_t loop_ns = 0;  ///< the sender's loop began
  std::int64_t sent_ns = 0;
};

/// What happened to an instance, for the in-process measurements.
enum class EventKind : std::int32_t {
  none = -1,
  constructed = 0,
  loop = 1,
  first_receive = 2,
  destroyed = 3
};

/// One entry: `slot` and `ns` are written first, `kind` last (release), so a reader that sees
/// a kind (acquire) sees the rest.
struct Event {
  std::int32_t slot = -1;  ///< the instance's `slot` parameter
  std::int64_t ns = 0;
  std::atomic<EventKind> kind{EventKind::none};
};

/// Appended to without locks by the instances (slot >= 0); reset by the benchmark between
/// runs, while no instance exists.
struct EventLog {
  static constexpr std::uint32_t capacity = 8192;
  std::atomic<std::uint32_t> count{0};
  Event events[capacity];

  void reset() noexcept {
    for (auto& e : events) e.kind.store(EventKind::none, std::memory_order_relaxed);
    count.store(0);
  }
};

}  // namespace bench_compage

ICOM_MESSAGE(bench_compage::Pulse, "bench_compage::Pulse");

/// The plugin's event log; the benchmark finds it with dlsym.
extern "C" bench_compage::EventLog* bench_compage_event_log();
