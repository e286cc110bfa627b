// Loop timing of a 1 kHz periodic component, next to the floor of a bare thread doing the
// same absolute-time sleeps, measured in the same run.
//
//   build/bin/bench_loop_jitter [seconds per scenario, default 5] [rate Hz, default 1000]
//
// Scenarios: default scheduling, then pinned to the last CPU with SCHED_FIFO 80 and mlock
// (where permitted; otherwise the warning says so and the row shows what happened).

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <spdlog/sinks/null_sink.h>

#include "compage/component.hpp"
#include "compage/config.hpp"
#include "compage/system.hpp"

namespace {

class JitterProbe : public compage::PeriodicComponent {
 public:
  using PeriodicComponent::PeriodicComponent;
  void step() override { ++ticks_; }

 private:
  unsigned long ticks_ = 0;
};

struct Row {
  std::string name;
  compage::LoopStatistics stats;
};

// The floor: a plain thread, clock_nanosleep(TIMER_ABSTIME) to the same deadlines.
compage::LoopStatistics raw_loop(double seconds, double rate, bool realtime, int cpu) {
  compage::LoopStatistics result;
  std::thread thread([&] {
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    if (realtime) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(static_cast<std::size_t>(cpu), &set);
      pthread_setaffinity_np(pthread_self(), sizeof set, &set);
      sched_param p{};
      p.sched_priority = 80;
      pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    }
    const auto period = compage::Duration(static_cast<long long>(1e9 / rate));
    compage::LoopRecorder recorder(period);
    using Clock = std::chrono::steady_clock;
    auto deadline = Clock::now();
    const auto end = deadline + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    while (deadline < end) {
      const auto start = Clock::now();
      const auto stop = Clock::now();
      recorder.record(deadline, start, stop);
      deadline += period;
      if (stop > deadline) {
        recorder.count_overrun();
        deadline += period * ((stop - deadline) / period + 1);
      }
      const auto ns = deadline.time_since_epoch().count();
      timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
    }
    result = recorder.snapshot();
  });
  thread.join();
  return result;
}

compage::LoopStatistics compage_loop(double seconds, double rate, bool realtime, int cpu) {
  std::string ini = fmt::format(
      "[system]\nprint_statistics = false\nduration = {}ms\n[jitter_probe:probe]\nrate_hz = {}\n",
      static_cast<long>(seconds * 1000), rate);
  if (realtime) ini += fmt::format("cpu = {}\nsched = fifo\npriority = 80\nmlock = true\n", cpu);
  auto config = compage::parse_system_config(ini, "bench.ini", compage::ComponentRegistry::global());
  compage::System system(std::move(config), std::make_shared<spdlog::sinks::null_sink_mt>());
  system.start();
  system.wait();
  const auto stats = system.status("probe").statistics;
  system.stop();
  return stats;
}

void print(const Row& row, const compage::LoopStatistics& floor) {
  const auto& p = row.stats.period;
  const double us = 1e-3;
  fmt::print("| {:<42} | {:>7} | {:>9.3f} | {:>8.2f} | {:>8.2f} | {:>8.2f} | {:>8.2f} | {:>6.2f} | {:>5} |\n",
             row.name, row.stats.iterations, p.mean_ns * 1e-6, p.stddev_ns * us, row.stats.deviation.p99_ns * us,
             row.stats.deviation.max_ns * us, row.stats.lateness.p99_ns * us,
             floor.period.stddev_ns > 0 ? p.stddev_ns / floor.period.stddev_ns : 0.0, row.stats.overruns);
}

}  // namespace

COMPAGE_COMPONENT(jitter_probe, JitterProbe, "periodic loop that does nothing: measures the loop itself")

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 5.0;
  const double rate = argc > 2 ? std::atof(argv[2]) : 1000.0;
  if (seconds <= 0 || rate <= 0) {
    fmt::print(stderr, "usage: {} [seconds > 0] [rate_hz > 0]\n", argv[0]);
    return 2;
  }
  const int cpu = static_cast<int>(std::thread::hardware_concurrency()) - 1;
  fmt::print("{} Hz loop, {} s per scenario, {} CPUs\n\n", rate, seconds, std::thread::hardware_concurrency());
  fmt::print("| {:<42} | {:>7} | {:>9} | {:>8} | {:>8} | {:>8} | {:>8} | {:>6} | {:>5} |\n", "scenario", "iter",
             "period ms", "sd us", "|dev| p99", "|dev| max", "late p99", "sd/flr", "overr");
  fmt::print("|{:-<44}|{:-<9}|{:-<11}|{:-<10}|{:-<10}|{:-<10}|{:-<10}|{:-<8}|{:-<7}|\n", "", "", "", "", "", "", "", "", "");
  for (const bool realtime : {false, true}) {
    const auto floor = raw_loop(seconds, rate, realtime, cpu);
    const std::string suffix = realtime ? fmt::format(", cpu {} FIFO 80", cpu) : ", default sched";
    print({"floor: raw clock_nanosleep" + suffix, floor}, floor);
    print({"compage periodic" + suffix, compage_loop(seconds, rate, realtime, cpu)}, floor);
  }
  fmt::print("\nsd = standard deviation of the period (the jitter); |dev| = |period - nominal| in us;\n"
             "late = start after deadline, in us;\n"
             "sd/flr = compage's jitter over the raw floor's in the same run.\n");
  return 0;
}
