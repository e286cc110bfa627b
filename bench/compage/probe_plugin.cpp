// The bench_compage plugin: bench_pulse publishes stamped pulses, bench_forward passes them on,
// bench_probe receives them and reports, to an event log in its process and to a file, the
// first pulse of every sending process it sees. Everything a start-up or restart figure needs
// travels in the pulse, so the benchmark never has to observe the processes from outside.

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <string>

#include <compage/component.hpp>
#include <compage/error.hpp>

#include "pulse.hpp"

namespace bench_compage {
namespace {

std::int64_t now_ns() noexcept {
  return std::chrono::steady_clock::now().time_since_epoch().count();
}

// When dlopen ran this plugin's initialisers in this process: the earliest point of a
// process's start-up a plugin can see.
const std::int64_t plugin_loaded_ns = now_ns();

EventLog event_log;

void record(std::int64_t slot, EventKind kind) noexcept {
  if (slot < 0) return;
  const std::uint32_t at = event_log.count.fetch_add(1, std::memory_order_relaxed);
  if (at >= EventLog::capacity) return;
  Event& e = event_log.events[at];
  e.slot = static_cast<std::int32_t>(slot);
  e.ns = now_ns();
  e.kind.store(kind, std::memory_order_release);
}

compage::Parameter output_parameter(const char* what) {
  return compage::Parameter::string("output", "",
                                    std::string("file to append a line to ") + what + "; empty = none");
}

/// An O_APPEND file written one line per write(), so that lines of several instances and
/// processes never interleave; -1 when `path` is empty.
int open_output(const std::string& path) {
  if (path.empty()) return -1;
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0) throw compage::Error("bench_compage: cannot open " + path);
  return fd;
}

void write_line(int fd, const char* line, int length) noexcept {
  if (fd >= 0 && length > 0) (void)!::write(fd, line, static_cast<std::size_t>(length));
}

compage::Parameter slot_parameter() {
  return compage::Parameter::integer("slot", -1, "index in the in-process event log; -1 = not recorded")
      .range(-1, 4095);
}

class PulseSource : public compage::Component {
 public:
  static compage::Schema parameters() {
    using compage::Parameter;
    return {slot_parameter(), Parameter::integer("group", 0, "carried in every pulse").range(0, 1 << 30),
            Parameter::duration("interval", std::chrono::milliseconds(1),
                                "time between pulses; the first goes at once")
                .min(0.0001),
            output_parameter("when it is destroyed")};
  }
  static compage::Ports ports() { return {compage::Port::publisher<Pulse>("out", "the pulses")}; }

  explicit PulseSource(compage::Context& ctx)
      : Component(ctx),
        out_(ctx.publisher<Pulse>("out")),
        slot_(param<std::int64_t>("slot")),
        group_(param<std::uint32_t>("group")),
        interval_(param<std::chrono::nanoseconds>("interval")),
        constructed_ns_(now_ns()),
        fd_(open_output(param<std::string>("output"))) {
    record(slot_, EventKind::constructed);
  }
  ~PulseSource() override {
    record(slot_, EventKind::destroyed);
    char line[128];
    write_line(fd_, line,
               std::snprintf(line, sizeof line, "destroyed pulse %u %d %lld\n", group_,
                             static_cast<int>(::getpid()), static_cast<long long>(now_ns())));
    if (fd_ >= 0) ::close(fd_);
  }

  void run() override {
    record(slot_, EventKind::loop);
    const std::int64_t loop_ns = now_ns();
    auto next = std::chrono::steady_clock::now();
    for (std::uint64_t index = 0; !stop_requested(); ++index) {
      if (auto loan = out_.loan()) {
        **loan = Pulse{static_cast<std::int32_t>(::getpid()),
                       group_,
                       index,
                       plugin_loaded_ns,
                       constructed_ns_,
                       loop_ns,
                       now_ns()};
        (void)out_.publish(std::move(*loan));
      }
      next += interval_;
      context().sleep_until(next);  // wakes at once on a stop request
    }
  }

 private:
  icom::Publisher<Pulse> out_;
  std::int64_t slot_;
  std::uint32_t group_;
  std::chrono::nanoseconds interval_;
  std::int64_t constructed_ns_;
  int fd_;
};

class PulseForward : public compage::Component {
 public:
  static compage::Schema parameters() { return {slot_parameter()}; }
  static compage::Ports ports() {
    return {compage::Port::subscriber<Pulse>("in", "pulses"),
            compage::Port::publisher<Pulse>("out", "the same pulses")};
  }

  explicit PulseForward(compage::Context& ctx)
      : Component(ctx),
        in_(ctx.subscriber<Pulse>("in")),
        out_(ctx.publisher<Pulse>("out")),
        slot_(param<std::int64_t>("slot")) {
    record(slot_, EventKind::constructed);
  }
  ~PulseForward() override { record(slot_, EventKind::destroyed); }

  void run() override {
    record(slot_, EventKind::loop);
    while (!stop_requested()) {
      auto sample = in_.receive(std::chrono::milliseconds(100));
      if (!sample) continue;
      if (auto loan = out_.loan()) {
        **loan = **sample;
        (void)out_.publish(std::move(*loan));
      }
    }
  }

 private:
  icom::Subscriber<Pulse> in_;
  icom::Publisher<Pulse> out_;
  std::int64_t slot_;
};

class PulseProbe : public compage::Component {
 public:
  static compage::Schema parameters() {
    using compage::Parameter;
    return {
        slot_parameter(),
        Parameter::string("output", "", "file to append a line to per new sending process; empty = none")};
  }
  static compage::Ports ports() { return {compage::Port::subscriber<Pulse>("in", "pulses")}; }

  explicit PulseProbe(compage::Context& ctx)
      : Component(ctx),
        in_(ctx.subscriber<Pulse>("in")),
        slot_(param<std::int64_t>("slot")),
        fd_(open_output(param<std::string>("output"))) {
    record(slot_, EventKind::constructed);
  }
  ~PulseProbe() override {
    record(slot_, EventKind::destroyed);
    char line[64];
    write_line(fd_, line,
               std::snprintf(line, sizeof line, "destroyed probe %lld\n", static_cast<long long>(now_ns())));
    if (fd_ >= 0) ::close(fd_);
  }

  void run() override {
    record(slot_, EventKind::loop);
    char ready[64];
    write_line(fd_, ready,
               std::snprintf(ready, sizeof ready, "ready %lld\n", static_cast<long long>(now_ns())));
    std::int32_t last_pid = 0;
    bool first = true;
    while (!stop_requested()) {
      auto sample = in_.receive(std::chrono::milliseconds(100));
      if (!sample) continue;
      const std::int64_t received_ns = now_ns();
      const Pulse& p = **sample;
      if (first) record(slot_, EventKind::first_receive);
      first = false;
      if (p.pid == last_pid) continue;
      last_pid = p.pid;
      char line[256];
      const int n =
          std::snprintf(line, sizeof line, "first %u %d %llu %lld %lld %lld %lld %lld\n", p.group, p.pid,
                        static_cast<unsigned long long>(p.index), static_cast<long long>(p.loaded_ns),
                        static_cast<long long>(p.constructed_ns), static_cast<long long>(p.loop_ns),
                        static_cast<long long>(p.sent_ns), static_cast<long long>(received_ns));
      write_line(fd_, line, n);
    }
  }

 private:
  icom::Subscriber<Pulse> in_;
  std::int64_t slot_;
  int fd_;
};

}  // namespace
}  // namespace bench_compage

extern "C" bench_compage::EventLog* bench_compage_event_log() {
  return &bench_compage::event_log;
}

COMPAGE_COMPONENT(bench_pulse, bench_compage::PulseSource, "publishes stamped pulses (bench_compage)")
COMPAGE_COMPONENT(bench_forward, bench_compage::PulseForward, "passes pulses on (bench_compage)")
COMPAGE_COMPONENT(bench_probe, bench_compage::PulseProbe,
                  "reports the first pulse of each sending process (bench_compage)")
