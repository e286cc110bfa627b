// icom one-way latency and throughput, next to floors measured in the same run:
// a raw two-thread / two-process index hand-off (futex and busy-poll), memcpy of the payload
// (what a deep copy costs), and iceoryx (bench_iceoryx, when built) at the same payloads.
//
//   build/bin/bench_icom [iterations per cell, default 2000] [--no-iceoryx]
//                        [--only latency|busy_poll|throughput]
//
// Wait strategies: block, spin_then_block, busy_poll, and busy_poll with `timestamps = false`
// on both endpoints (no publish-time stamp, no latency statistics: what a busy-poll endpoint on
// a dedicated core may configure; docs/icom.md).
//
// Throughput (policy block, depth 2) is measured inproc (two threads) and over shm between
// two processes (a forked child subscribes), next to a raw index stream of the same depth
// and the copy-bound rate of one memcpy per frame.
//
// Latency is measured ping-pong (a small reply before the next message), so nothing queues:
// the sender stamps CLOCK_MONOTONIC into the frame header, the receiver subtracts it. Sender on
// CPU 0, receiver on the last CPU.

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <fmt/format.h>
#include <icom/icom.hpp>

#include "handoff_floor.hpp"

namespace {

using namespace std::chrono_literals;

constexpr std::array<std::size_t, 5> payloads{64, 4096, 65536, 1572864, 9437184};

struct Pong {
  std::uint64_t sequence = 0;
};

std::int64_t now_ns() {
  return std::chrono::steady_clock::now().time_since_epoch().count();
}
int last_cpu() {
  return std::max(0, static_cast<int>(std::thread::hardware_concurrency()) - 1);
}

// How a cell's endpoints wait, and whether they stamp and time messages.
struct Mode {
  icom::WaitStrategy wait;
  bool timestamps;
  const char* name;
};

icom::TopicOptions topic(const std::string& name, icom::Transport transport, Mode mode,
                         std::size_t max_payload) {
  icom::TopicOptions options;
  options.name = name;
  options.transport = transport;
  options.wait = mode.wait;
  options.timestamps = mode.timestamps;
  options.max_payload = max_payload;
  options.depth = 2;
  options.policy = icom::Policy::keep_latest;
  return options;
}

// The receiving side: answers every ping with a pong, records ping latencies.
std::vector<std::int64_t> echo(icom::Domain& domain, icom::Transport transport, Mode wait,
                               std::size_t payload, int total) {
  auto ping = domain.subscriber<icom::Frame>(topic("bench/ping", transport, wait, payload));
  auto pong = domain.publisher<Pong>(topic("bench/pong", transport, wait, 64));
  std::vector<std::int64_t> latencies;
  latencies.reserve(static_cast<std::size_t>(total));
  // Announce readiness until the first ping shows up (the sender may attach later).
  while (true) {
    (void)pong.publish(Pong{0});
    auto sample = ping.receive(2ms);
    if (!sample) continue;
    latencies.push_back(now_ns() - sample->header().timestamp_ns);
    (void)pong.publish(Pong{sample->header().sequence});
    break;
  }
  while (static_cast<int>(latencies.size()) < total) {
    auto sample = ping.receive(5s);
    if (!sample) break;
    const auto latency = now_ns() - sample->header().timestamp_ns;
    const auto sequence = sample->header().sequence;
    sample->release();
    latencies.push_back(latency);
    (void)pong.publish(Pong{sequence});
  }
  return latencies;
}

// The sending side: one ping at a time, each after the previous one's pong.
bool ping(icom::Domain& domain, icom::Transport transport, Mode wait, std::size_t payload, int total) {
  auto pong = domain.subscriber<Pong>(topic("bench/pong", transport, wait, 64));
  auto out = domain.publisher<icom::Frame>(topic("bench/ping", transport, wait, payload));
  // Wait for the receiver's readiness.
  const auto give_up = std::chrono::steady_clock::now() + 10s;
  while (true) {
    if (auto ready = pong.receive(10ms); ready && ready->get()->sequence == 0) break;
    if (std::chrono::steady_clock::now() > give_up) return false;
  }
  for (int i = 1; i <= total; ++i) {
    auto loan = out.loan(payload);
    if (!loan) return false;
    loan->header().sequence = static_cast<std::uint64_t>(i);
    loan->header().timestamp_ns = now_ns();
    if (!out.publish(std::move(*loan))) return false;
    while (true) {
      auto reply = pong.receive(5s);
      if (!reply) return false;
      if (reply->get()->sequence == static_cast<std::uint64_t>(i)) break;
    }
  }
  return true;
}

bench::Latency drop_warmup(std::vector<std::int64_t> samples, std::size_t warmup) {
  if (samples.size() > warmup) samples.erase(samples.begin(), samples.begin() + static_cast<long>(warmup));
  return bench::summarise(std::move(samples));
}

constexpr int warmup = 100;

bench::Latency inproc_latency(Mode wait, std::size_t payload, int iterations) {
  icom::Domain domain(fmt::format("bench-{}", getpid()), icom::Transport::inproc);
  std::vector<std::int64_t> latencies;
  std::thread receiver([&] {
    bench::pin_to_cpu(last_cpu());
    latencies = echo(domain, icom::Transport::inproc, wait, payload, iterations + warmup);
  });
  bench::pin_to_cpu(0);
  const bool ok = ping(domain, icom::Transport::inproc, wait, payload, iterations + warmup);
  receiver.join();
  if (!ok) fmt::print(stderr, "inproc run failed\n");
  return drop_warmup(std::move(latencies), warmup);
}

bench::Latency shm_latency(Mode wait, std::size_t payload, int iterations) {
  const std::string system = fmt::format("bench-{}-{}", getpid(), payload);
  const int total = iterations + warmup;
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t child = fork();
  if (child == 0) {
    close(fds[0]);
    bench::pin_to_cpu(last_cpu());
    std::vector<std::int64_t> latencies;
    {
      icom::Domain domain(system, icom::Transport::shm);
      latencies = echo(domain, icom::Transport::shm, wait, payload, total);
    }
    const auto bytes = latencies.size() * sizeof(std::int64_t);
    std::size_t written = 0;
    while (written < bytes) {
      const auto n =
          write(fds[1], reinterpret_cast<const char*>(latencies.data()) + written, bytes - written);
      if (n <= 0) break;
      written += static_cast<std::size_t>(n);
    }
    _exit(0);
  }
  close(fds[1]);
  bench::pin_to_cpu(0);
  bool ok = false;
  {
    icom::Domain domain(system, icom::Transport::shm);
    ok = ping(domain, icom::Transport::shm, wait, payload, total);
  }
  std::vector<std::int64_t> latencies(static_cast<std::size_t>(total));
  std::size_t got = 0;
  const auto bytes = latencies.size() * sizeof(std::int64_t);
  while (got < bytes) {
    const auto n = read(fds[0], reinterpret_cast<char*>(latencies.data()) + got, bytes - got);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  close(fds[0]);
  int status = 0;
  waitpid(child, &status, 0);
  latencies.resize(got / sizeof(std::int64_t));
  if (!ok) fmt::print(stderr, "shm run failed\n");
  return drop_warmup(std::move(latencies), warmup);
}

// Throughput: the writer streams frames under Policy::block (it waits for a free slot), the
// reader takes them as they come; messages per second over `count` frames.
double throughput(icom::Transport transport, std::size_t payload, int count) {
  icom::Domain domain(fmt::format("bench-tp-{}", getpid()), transport);
  auto options =
      topic("bench/stream", transport, Mode{icom::WaitStrategy::spin_then_block, true, ""}, payload);
  options.policy = icom::Policy::block;
  options.block_timeout = 5s;
  auto in = domain.subscriber<icom::Frame>(options);
  auto out = domain.publisher<icom::Frame>(options);
  int received = 0;
  std::thread reader([&] {
    bench::pin_to_cpu(last_cpu());
    while (received < count) {
      auto sample = in.receive(5s);
      if (!sample) break;
      ++received;
    }
  });
  bench::pin_to_cpu(0);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < count; ++i) {
    auto loan = out.loan(payload);
    if (!loan) break;
    loan->header().sequence = static_cast<std::uint64_t>(i);
    if (!out.publish(std::move(*loan))) break;
  }
  reader.join();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return received / seconds;
}

// The same between two processes: a forked child (this process has no thread yet) subscribes
// and takes the frames; it says when it is attached and, at the end, how many it got and when
// it took the last (CLOCK_MONOTONIC, comparable with ours).
double shm_throughput(std::size_t payload, int count) {
  const std::string system = fmt::format("bench-tp-{}-{}", getpid(), payload);
  auto options = topic("bench/stream", icom::Transport::shm,
                       Mode{icom::WaitStrategy::spin_then_block, true, ""}, payload);
  options.policy = icom::Policy::block;
  options.block_timeout = 5s;
  int ready[2], done[2];
  if (pipe(ready) != 0) return 0;
  if (pipe(done) != 0) return 0;
  const pid_t child = fork();
  if (child == 0) {
    close(ready[0]);
    close(done[0]);
    bench::pin_to_cpu(last_cpu());
    std::int64_t report[2] = {0, 0};  // frames received, time of the last
    {
      icom::Domain domain(system, icom::Transport::shm);
      auto in = domain.subscriber<icom::Frame>(options);
      if (write(ready[1], "r", 1) != 1) _exit(1);
      while (report[0] < count) {
        auto sample = in.receive(5s);
        if (!sample) break;
        ++report[0];
      }
      report[1] = now_ns();
    }
    if (write(done[1], report, sizeof report) != static_cast<ssize_t>(sizeof report)) _exit(1);
    _exit(0);
  }
  close(ready[1]);
  close(done[1]);
  bench::pin_to_cpu(0);
  double rate = 0;
  {
    icom::Domain domain(system, icom::Transport::shm);
    auto out = domain.publisher<icom::Frame>(options);
    char byte = 0;
    if (read(ready[0], &byte, 1) == 1) {
      const std::int64_t start = now_ns();
      for (int i = 0; i < count; ++i) {
        auto loan = out.loan(payload);
        if (!loan) break;
        loan->header().sequence = static_cast<std::uint64_t>(i);
        if (!out.publish(std::move(*loan))) break;
      }
      std::int64_t report[2] = {0, 0};
      if (read(done[0], report, sizeof report) == static_cast<ssize_t>(sizeof report) && report[1] > start) {
        rate = static_cast<double>(report[0]) / (static_cast<double>(report[1] - start) / 1e9);
      }
    }
  }
  close(ready[0]);
  close(done[0]);
  int status = 0;
  waitpid(child, &status, 0);
  return rate;
}

struct Throughput {
  double rate = 0;   // frames/s
  double floor = 0;  // raw index stream, depth 2, frames/s, best of the rounds, in turn with the cell
};

std::string size_name(std::size_t bytes) {
  if (bytes >= (1u << 20)) return fmt::format("{:.1f} MB", static_cast<double>(bytes) / 1e6);
  if (bytes >= 1024) return fmt::format("{} KiB", bytes / 1024);
  return fmt::format("{} B", bytes);
}

std::string us(double ns) {
  return fmt::format("{:.2f}", ns / 1e3);
}

// iceoryx peer figures from bench_iceoryx (same directory), keyed by (mode, payload).
std::map<std::pair<std::string, std::size_t>, bench::Latency> run_iceoryx(const std::string& self,
                                                                          int iterations) {
  std::map<std::pair<std::string, std::size_t>, bench::Latency> out;
  const std::string dir = self.substr(0, self.find_last_of('/') + 1);
  const std::string exe = dir + "bench_iceoryx";
  if (access(exe.c_str(), X_OK) != 0) {
    fmt::print(stderr, "bench_iceoryx not built: no iceoryx figures\n");
    return out;
  }
  const std::string command = fmt::format("{} --iterations {} --mode both", exe, iterations);
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  char line[512];
  while (std::fgets(line, sizeof line, pipe) != nullptr) {
    char mode[32];
    unsigned long long payload = 0, samples = 0;
    double median = 0, p99 = 0;
    if (std::sscanf(line, "iceoryx %31s %llu %lf %lf %llu", mode, &payload, &median, &p99, &samples) == 5) {
      out[{mode, static_cast<std::size_t>(payload)}] = {samples, median, p99};
    }
  }
  if (pclose(pipe) != 0) fmt::print(stderr, "bench_iceoryx failed; its figures may be incomplete\n");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int iterations = 2000;
  bool iceoryx = true;
  std::string only;  // "", "latency", "busy_poll" or "throughput"
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--no-iceoryx") == 0) {
      iceoryx = false;
    } else if (std::strcmp(argv[i], "--only") == 0 && i + 1 < argc) {
      only = argv[++i];
    } else {
      iterations = std::atoi(argv[i]);
    }
  }
  if (iterations < 10 ||
      (!only.empty() && only != "latency" && only != "busy_poll" && only != "throughput")) {
    fmt::print(stderr, "usage: {} [iterations >= 10] [--no-iceoryx] [--only latency|busy_poll|throughput]\n",
               argv[0]);
    return 2;
  }
  const bool latency = only != "throughput";
  const bool streams = only.empty() || only == "throughput";
  if (only == "busy_poll") iceoryx = false;
  // The shm runs fork: measure them first, while this process has no other thread.
  using W = icom::WaitStrategy;
  std::vector<Mode> waits{{W::block, true, "block"},
                          {W::spin_then_block, true, "spin_then_block"},
                          {W::busy_poll, true, "busy_poll"},
                          {W::busy_poll, false, "busy_poll, timestamps off"}};
  if (only == "busy_poll")
    waits = {{W::busy_poll, true, "busy_poll"}, {W::busy_poll, false, "busy_poll, timestamps off"}};
  if (!latency) waits.clear();
  std::map<std::tuple<int, int, std::size_t>, bench::Latency> results;  // (transport, wait, payload)
  // Each cell's floor is measured right before it: on a shared machine the load drifts within
  // a run, and a floor taken minutes earlier would skew the ratio either way.
  std::map<std::tuple<int, int, std::size_t>, bench::Latency> floors;
  const auto floor_for = [&](int transport, W wait) {
    const auto wake = wait == W::busy_poll ? bench::Wake::spin : bench::Wake::futex;
    const int count = wake == bench::Wake::spin ? iterations * 5 : iterations;
    return transport == 0 ? bench::thread_handoff(wake, count) : bench::process_handoff(wake, count);
  };
  for (std::size_t w = 0; w < waits.size(); ++w) {
    for (const auto payload : payloads) {
      floors[{1, static_cast<int>(w), payload}] = floor_for(1, waits[w].wait);
      results[{1, static_cast<int>(w), payload}] = shm_latency(waits[w], payload, iterations);
    }
  }
  // Throughput over shm (forks too), each cell after its floor: a raw two-process index
  // stream through a ring of the same depth.
  const int stream_count = std::max(1000, iterations * 5);
  constexpr std::uint32_t stream_depth = 2;
  // Best of a few rounds, floor and icom taken in turn: a rate only ever loses to the load of a
  // shared machine (a spinning side preempted), so the best round is the one least disturbed.
  constexpr int stream_rounds = 3;
  std::map<std::pair<int, std::size_t>, Throughput> throughputs;  // (transport, payload)
  if (streams) {
    for (const auto payload : payloads) {
      auto& cell = throughputs[{1, payload}];
      for (int round = 0; round < stream_rounds; ++round) {
        cell.floor = std::max(cell.floor, bench::stream_rate(true, stream_count * 10, stream_depth));
        cell.rate = std::max(cell.rate, shm_throughput(payload, stream_count));
      }
    }
  }
  bench::Latency process_futex, process_spin;
  if (latency) {
    process_futex = bench::process_handoff(bench::Wake::futex, iterations);
    process_spin = bench::process_handoff(bench::Wake::spin, iterations * 5);
  }
  std::map<std::pair<std::string, std::size_t>, bench::Latency> iox;
  if (iceoryx && latency) iox = run_iceoryx(argv[0], iterations);
  for (std::size_t w = 0; w < waits.size(); ++w) {
    for (const auto payload : payloads) {
      floors[{0, static_cast<int>(w), payload}] = floor_for(0, waits[w].wait);
      results[{0, static_cast<int>(w), payload}] = inproc_latency(waits[w], payload, iterations);
    }
  }
  if (streams) {
    for (const auto payload : payloads) {
      auto& cell = throughputs[{0, payload}];
      for (int round = 0; round < stream_rounds; ++round) {
        cell.floor = std::max(cell.floor, bench::stream_rate(false, stream_count * 10, stream_depth));
        cell.rate = std::max(cell.rate, throughput(icom::Transport::inproc, payload, stream_count));
      }
    }
  }

  if (latency) {
    const auto thread_futex = bench::thread_handoff(bench::Wake::futex, iterations);
    const auto thread_spin = bench::thread_handoff(bench::Wake::spin, iterations * 5);
    fmt::print("## Floors (index hand-off, one-way, ping-pong; {} CPUs)\n\n",
               std::thread::hardware_concurrency());
    fmt::print("| floor | median us | p99 us |\n|---|---|---|\n");
    if (only != "busy_poll")
      fmt::print("| two threads, futex | {} | {} |\n", us(thread_futex.median_ns), us(thread_futex.p99_ns));
    fmt::print("| two threads, busy-poll | {} | {} |\n", us(thread_spin.median_ns), us(thread_spin.p99_ns));
    if (only != "busy_poll")
      fmt::print("| two processes, futex | {} | {} |\n", us(process_futex.median_ns),
                 us(process_futex.p99_ns));
    fmt::print("| two processes, busy-poll | {} | {} |\n", us(process_spin.median_ns),
               us(process_spin.p99_ns));
  }
  if (latency || streams) {
    fmt::print(
        "\n## memcpy of the payload (cold): what a deep copy costs\n\n| payload | median us | p99 us | GB/s "
        "|\n|---|---|---|---|\n");
  }
  std::map<std::size_t, double> copy_rate;  // bytes/s of one cold memcpy
  for (const auto payload : payloads) {
    const auto m = bench::memcpy_cost(payload, std::max(50, iterations / 10));
    copy_rate[payload] = m.median_ns > 0 ? static_cast<double>(payload) / (m.median_ns / 1e9) : 0;
    fmt::print("| {} | {} | {} | {:.1f} |\n", size_name(payload), us(m.median_ns), us(m.p99_ns),
               copy_rate[payload] / 1e9);
  }

  if (latency) {
    fmt::print("\n## icom one-way latency (median / p99 us) and ratios\n\n");
    fmt::print(
        "x64B = median over the 64 B median (payload independence); xfloor = median over the median of\n"
        "the floor measured right before the cell (block and spin_then_block: futex floor; busy_poll:\n"
        "busy-poll floor; two threads for inproc, two processes for shm).\n\n");
    fmt::print(
        "| transport | wait | payload | median | p99 | x64B | floor | xfloor | iceoryx median | icom/iceoryx "
        "|\n");
    fmt::print("|---|---|---|---|---|---|---|---|---|---|\n");
    for (int t = 0; t < 2; ++t) {
      for (std::size_t w = 0; w < waits.size(); ++w) {
        const auto& base = results[{t, static_cast<int>(w), payloads.front()}];
        for (const auto payload : payloads) {
          const auto& r = results[{t, static_cast<int>(w), payload}];
          const auto& floor = floors[{t, static_cast<int>(w), payload}];
          std::string peer = "-", ratio = "-";
          const char* mode = waits[w].wait == W::busy_poll ? "polling"
                             : waits[w].wait == W::block   ? "waitset"
                                                           : "";
          if (t == 1 && *mode != '\0') {
            if (const auto it = iox.find({mode, payload}); it != iox.end() && it->second.median_ns > 0) {
              peer = us(it->second.median_ns);
              ratio = fmt::format("{:.2f}", r.median_ns / it->second.median_ns);
            }
          }
          fmt::print("| {} | {} | {} | {} | {} | {:.2f} | {} | {:.2f} | {} | {} |\n",
                     t == 0 ? "inproc" : "shm", waits[w].name, size_name(payload), us(r.median_ns),
                     us(r.p99_ns), base.median_ns > 0 ? r.median_ns / base.median_ns : 0, us(floor.median_ns),
                     floor.median_ns > 0 ? r.median_ns / floor.median_ns : 0, peer, ratio);
        }
      }
    }
  }

  if (streams) {
    fmt::print(
        "\n## icom throughput (policy block, depth 2, spin_then_block; frames streamed as fast as they are "
        "taken)\n\n");
    fmt::print(
        "floor = a raw index stream through a depth-2 ring (busy-polling; two threads for inproc,\n"
        "two processes for shm), measured in turn with the cell, both best of 3 rounds; xfloor =\n"
        "frames/s over it; copy-bound = frames/s of one cold memcpy of the payload per frame (what a\n"
        "copying transport could at most reach); MB/s = payload bytes handed over (not copied, not\n"
        "touched).\n\n");
    fmt::print(
        "| transport | payload | frames/s | MB/s | floor frames/s | xfloor | copy-bound frames/s | x "
        "copy-bound |\n");
    fmt::print("|---|---|---|---|---|---|---|---|\n");
    for (int t = 0; t < 2; ++t) {
      for (const auto payload : payloads) {
        const auto& cell = throughputs[{t, payload}];
        const double copy_frames = copy_rate[payload] / static_cast<double>(payload);
        fmt::print("| {} | {} | {:.0f} | {:.0f} | {:.0f} | {:.2f} | {:.0f} | {:.2f} |\n",
                   t == 0 ? "inproc" : "shm", size_name(payload), cell.rate,
                   cell.rate * static_cast<double>(payload) / 1e6, cell.floor,
                   cell.floor > 0 ? cell.rate / cell.floor : 0, copy_frames,
                   copy_frames > 0 ? cell.rate / copy_frames : 0);
      }
    }
  }
  return 0;
}
