// bench_dds: icom over DDS next to Cyclone's own ddsperf, same sizes, same configuration
// (icom's default loopback configuration, given to ddsperf through CYCLONEDDS_URI), same run.
//   round trip: ping process publishes a frame, pong process echoes it (one-way = rtt / 2);
//   ddsperf's printed latency is half its round trip (see ddsperf_rtt), doubled here
//   throughput: a publisher as fast as it can (reliable, KEEP_ALL), the subscriber counts
//   peers: ddsperf in its default listener mode (answers in Cyclone's receive thread) and in
//   waitset mode (a thread of its own waits and answers, as an icom reader does); the futex
//   hand-off between two threads, measured right before, is what each such thread hop costs
// Usage: bench_dds [seconds=2] [sizes=64,4096,65536,1500000,9437184] [ddsperf=ddsperf]
//                  [wait=block|spin_then_block|busy_poll] (icom's endpoints)
//                  [throughput=on|off] (off: round trips only, the throughput columns stay 0)
//                  [policy=block|keep_latest] (the round-trip endpoints; default block)
//                  [receive=receive|handler] (handler: icom's ping and pong answer in
//                  Subscriber::on_message(), in Cyclone's receive thread; the throughput sink
//                  keeps receive())
//                  [flood_depth=1024] (`depth` of the throughput topic, see g_flood_depth)
//                  [slices=N] (N > 1: icom and ddsperf's listener mode in turn N times per
//                  size, `seconds` each, the first of a pair alternating: a ratio per pair,
//                  then their median; the same for the throughputs unless throughput=off. The
//                  machine's state moves between runs of a few seconds; a pair measured back to
//                  back shares it more often)
// Prints a Markdown table with the command line. `bench_dds config` prints icom's default Cyclone
// configuration, which ddsperf gets as CYCLONEDDS_URI (to run ddsperf by hand the same way).

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <icom/icom.hpp>

#include "handoff_floor.hpp"

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// The reader's wait strategy (wait=block|spin_then_block|busy_poll), for icom's endpoints.
icom::WaitStrategy g_wait = icom::WaitStrategy::block;
// receive=handler: icom's ping and pong answer in Subscriber::on_message() (in Cyclone's
// receive thread, as ddsperf's listener mode does) instead of in receive().
bool g_handler = false;
// policy=keep_latest: the round-trip endpoints KEEP_LAST (as ddsperf's ping and pong, keep-last-1)
// instead of block (KEEP_ALL, the writer bounded to `depth` unacknowledged samples).
bool g_rtt_block = true;
// flood_depth=N: `depth` of the throughput topic (policy block: at most N unacknowledged
// samples per writer). ddsperf's publisher has no such count limit, only Cyclone's byte
// watermark (WhcHigh, 500 kB by default); with depth 8, 64-byte samples waited for an
// acknowledgement every 8 samples. The default, 1024, leaves the byte watermark to bind at
// every size measured, as for ddsperf.
std::uint32_t g_flood_depth = 1024;

icom::TopicOptions frames(const std::string& name, bool block, std::uint32_t depth = 8) {
  icom::TopicOptions options;
  options.name = name;
  options.transport = icom::Transport::dds;
  options.max_payload = 10u << 20;
  options.depth = block ? depth : 2;
  options.policy = block ? icom::Policy::block : icom::Policy::keep_latest;
  options.block_timeout = 5s;
  options.wait = g_wait;
  return options;
}

icom::Domain domain(int id) {
  icom::DdsSettings settings;
  settings.domain_id = id;
  return icom::Domain("bench", icom::Transport::dds, settings);
}

// Child: echoes every frame of "ping" on "pong", until killed.
int pong(int id) {
  auto d = domain(id);
  auto sub = d.subscriber<icom::Frame>(frames("ping", g_rtt_block));
  auto pub = d.publisher<icom::Frame>(frames("pong", g_rtt_block));
  if (g_handler) {
    sub.on_message(
        [&](const icom::FrameSample& frame) { (void)pub.publish(frame.header(), frame.payload()); });
    for (;;) std::this_thread::sleep_for(1s);
  }
  for (;;) {
    auto frame = sub.receive(1s);
    if (frame) (void)pub.publish(frame->header(), frame->payload());
  }
}

// Child: counts frames on "flood" and prints "count bytes seconds" after `seconds` of traffic.
int sink(int id, double seconds) {
  auto d = domain(id);
  auto sub = d.subscriber<icom::Frame>(frames("flood", true, g_flood_depth));
  std::uint64_t count = 0, bytes = 0;
  Clock::time_point first{};
  for (;;) {
    auto frame = sub.receive(3s);
    if (!frame) break;
    if (count == 0) first = Clock::now();
    ++count;
    bytes += frame->payload().size();
    if (std::chrono::duration<double>(Clock::now() - first).count() >= seconds) break;
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - first).count();
  std::printf("%llu %llu %.6f\n", static_cast<unsigned long long>(count),
              static_cast<unsigned long long>(bytes), elapsed);
  return 0;
}

pid_t spawn(const std::vector<std::string>& args, int* out_fd = nullptr, const char* env = nullptr) {
  int fds[2] = {-1, -1};
  if (out_fd && ::pipe(fds) != 0) return -1;
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (env) ::setenv("CYCLONEDDS_URI", env, 1);
    if (out_fd) {
      ::dup2(fds[1], 1);
      ::close(fds[0]);
    } else if (const int null = ::open("/dev/null", O_WRONLY); null >= 0) {
      ::dup2(null, 1);
    }
    if (const int null = ::open("/dev/null", O_WRONLY); null >= 0) ::dup2(null, 2);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    ::_exit(127);
  }
  if (out_fd) {
    ::close(fds[1]);
    *out_fd = fds[0];
  }
  return pid;
}

std::string read_all(int fd) {
  std::string text;
  char buffer[4096];
  ssize_t n;
  while ((n = ::read(fd, buffer, sizeof buffer)) > 0) text.append(buffer, static_cast<std::size_t>(n));
  ::close(fd);
  return text;
}

struct Rtt {
  double median_us = 0, mean_us = 0;
};

Rtt icom_rtt(const std::string& self, int id, std::size_t size, double seconds) {
  const pid_t child = spawn({self, "pong", std::to_string(id)});
  auto d = domain(id);
  auto pub = d.publisher<icom::Frame>(frames("ping", g_rtt_block));
  auto sub = d.subscriber<icom::Frame>(frames("pong", g_rtt_block));
  std::vector<std::byte> payload(size, std::byte{1});
  icom::FrameHeader header{};
  // Wait for the echo path to work. Every ping carries its number and only its own echo ends
  // a round trip: an echo of a warm-up ping that arrives late would otherwise be taken for the
  // next one's, leaving two pings in flight and measuring a pipeline, not a round trip.
  std::uint64_t number = 0;
  for (int i = 0; i < 500; ++i) {
    header.sequence = ++number;
    (void)pub.publish(header, payload);
    if (sub.receive(20ms)) break;
  }
  std::vector<double> samples;
  const auto until = Clock::now() + std::chrono::duration<double>(seconds);
  if (g_handler) {
    // The next ping goes out from the echo's handler, in Cyclone's receive thread; this
    // thread only starts it (and restarts it should an echo be lost) and waits.
    samples.reserve(static_cast<std::size_t>(seconds * 200000));
    std::atomic<std::uint64_t> expected{0};
    std::atomic<std::int64_t> sent_ns{0};
    std::atomic<bool> done{false};
    auto ping = [&] {
      header.sequence = ++number;
      expected.store(number, std::memory_order_release);
      sent_ns.store(Clock::now().time_since_epoch().count(), std::memory_order_release);
      (void)pub.publish(header, payload);
    };
    sub.on_message([&](const icom::FrameSample& echo) {
      if (done.load(std::memory_order_acquire) ||
          echo.header().sequence != expected.load(std::memory_order_acquire))
        return;
      const auto now = Clock::now();
      samples.push_back(static_cast<double>(now.time_since_epoch().count() - sent_ns.load()) / 1000.0);
      if (now >= until) {
        done.store(true, std::memory_order_release);
        return;
      }
      ping();
    });
    std::uint64_t last = 0;
    while (!done.load(std::memory_order_acquire)) {
      if (expected.load() == last) ping();  // a lost echo (or the first ping)
      last = expected.load();
      std::this_thread::sleep_for(500ms);
    }
  }
  while (!g_handler && Clock::now() < until) {
    const auto start = Clock::now();
    header.sequence = ++number;
    if (!pub.publish(header, payload)) continue;
    bool answered = false;
    while (!answered) {
      auto echo = sub.receive(2s);
      if (!echo) break;
      answered = echo->header().sequence == number;
    }
    if (answered) samples.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
  }
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  Rtt rtt;
  if (samples.empty()) return rtt;
  std::sort(samples.begin(), samples.end());
  rtt.median_us = samples[samples.size() / 2];
  double sum = 0;
  for (double s : samples) sum += s;
  rtt.mean_us = sum / static_cast<double>(samples.size());
  return rtt;
}

struct Rate {
  double samples_per_s = 0, mb_per_s = 0;
};

Rate icom_throughput(const std::string& self, int id, std::size_t size, double seconds) {
  int fd = -1;
  const pid_t child = spawn({self, "sink", std::to_string(id), std::to_string(seconds)}, &fd);
  auto d = domain(id);
  auto pub = d.publisher<icom::Frame>(frames("flood", true, g_flood_depth));
  std::this_thread::sleep_for(500ms);  // discovery
  std::vector<std::byte> payload(size, std::byte{2});
  int status = 0;
  while (::waitpid(child, &status, WNOHANG) == 0) {
    auto loan = pub.loan(size);
    if (!loan) continue;
    std::memcpy(loan->payload().data(), payload.data(), size);  // as an application fills it
    (void)pub.publish(std::move(*loan));
  }
  unsigned long long count = 0, bytes = 0;
  double elapsed = 0;
  const std::string text = read_all(fd);
  if (std::sscanf(text.c_str(), "%llu %llu %lf", &count, &bytes, &elapsed) != 3 || elapsed <= 0) return {};
  return {static_cast<double>(count) / elapsed, static_cast<double>(bytes) / elapsed / 1e6};
}

// `mode`: listener (ddsperf's default: answers inside Cyclone's receive thread) or waitset (a
// thread of its own waits and answers, as an icom reader does).
Rtt ddsperf_rtt(const std::string& ddsperf, const std::string& config, int id, std::size_t size,
                double seconds, const std::string& mode) {
  const auto dur = std::to_string(static_cast<int>(seconds + 2));
  const pid_t pong_pid = spawn(
      {ddsperf, "-i", std::to_string(id), "-D", std::to_string(static_cast<int>(seconds + 4)), "pong", mode},
      nullptr, config.c_str());
  int fd = -1;
  const pid_t ping_pid =
      spawn({ddsperf, "-i", std::to_string(id), "-D", dur, "ping", "size", std::to_string(size), mode}, &fd,
            config.c_str());
  const std::string text = read_all(fd);
  ::waitpid(ping_pid, nullptr, 0);
  ::kill(pong_pid, SIGKILL);
  ::waitpid(pong_pid, nullptr, 0);
  // ddsperf prints, once a second, "... size S mean Xus min ... 50% Yus ... cnt N" where X and Y
  // are HALF the round trip: its pong handler records (now - ping's source timestamp) / 2
  // (process_pong() in ddsperf.c). Checked here: its pings go back to back, so N round trips
  // fill a second, yet N * X = 0.5 s. The round trip is 2 * X. The first report (discovery,
  // warm-up) is skipped; the median is the median of the per-second medians, the mean the
  // count-weighted mean over the reports.
  Rtt rtt;
  std::vector<double> medians;
  double sum = 0, count = 0;
  bool first = true;
  for (std::size_t at = text.find(" mean "); at != std::string::npos; at = text.find(" mean ", at + 1)) {
    double mean = 0, median = 0, cnt = 0;
    const std::size_t fifty = text.find(" 50% ", at), end = text.find('\n', at);
    const std::size_t counted = text.find(" cnt ", at);
    if (fifty == std::string::npos || counted == std::string::npos || counted > end) break;
    if (std::sscanf(text.c_str() + at, " mean %lfus", &mean) != 1 ||
        std::sscanf(text.c_str() + fifty, " 50%% %lfus", &median) != 1 ||
        std::sscanf(text.c_str() + counted, " cnt %lf", &cnt) != 1)
      continue;
    if (first) {
      first = false;
      continue;
    }
    medians.push_back(2 * median);
    sum += 2 * mean * cnt;
    count += cnt;
  }
  if (medians.empty() || count == 0) return rtt;
  std::sort(medians.begin(), medians.end());
  rtt.median_us = medians[medians.size() / 2];
  rtt.mean_us = sum / count;
  return rtt;
}

Rate ddsperf_throughput(const std::string& ddsperf, const std::string& config, int id, std::size_t size,
                        double seconds) {
  int fd = -1;
  const int total = static_cast<int>(seconds + 1);
  const pid_t sub =
      spawn({ddsperf, "-i", std::to_string(id), "-D", std::to_string(total + 1), "sub"}, &fd, config.c_str());
  std::this_thread::sleep_for(300ms);
  const pid_t pub = spawn(
      {ddsperf, "-i", std::to_string(id), "-D", std::to_string(total), "pub", "size", std::to_string(size)},
      nullptr, config.c_str());
  ::waitpid(pub, nullptr, 0);
  const std::string text = read_all(fd);
  ::waitpid(sub, nullptr, 0);
  // "... rate X kS/s Y Mb/s (X kS/s Y Mb/s)": the average in parentheses.
  Rate rate;
  const std::size_t at = text.rfind("Mb/s (");
  if (at == std::string::npos) return rate;
  double ks = 0, mbit = 0;
  if (std::sscanf(text.c_str() + at, "Mb/s (%lf kS/s %lf Mb/s)", &ks, &mbit) == 2) {
    rate.samples_per_s = ks * 1000;
    rate.mb_per_s = mbit / 8;  // Mb/s (bits) to MB/s
  }
  return rate;
}

std::string human(std::size_t size) {
  if (size >= (1u << 20) && size % (1u << 20) == 0) return std::to_string(size >> 20) + " MiB";
  if (size >= 1000000) return std::to_string(static_cast<double>(size) / 1e6).substr(0, 3) + " MB";
  if (size >= 1024 && size % 1024 == 0) return std::to_string(size >> 10) + " KiB";
  return std::to_string(size) + " B";
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

// `slices` pairs of measurements, icom() and peer() in turn, the first of a pair alternating;
// prints one table row: the medians of each side, the median of the pairs' ratios (icom / peer,
// or peer / icom with `peer_over_icom`), their range and the ratios in pair order. A pair where
// either side measured nothing is left out.
template <typename Icom, typename Peer>
void pairs_row(std::size_t size, int slices, bool peer_over_icom, Icom&& icom, Peer&& peer) {
  std::vector<double> a, b, ratios;
  for (int k = 0; k < slices; ++k) {
    double x = 0, y = 0;
    if (k % 2 == 0) {
      x = icom();
      y = peer();
    } else {
      y = peer();
      x = icom();
    }
    if (x <= 0 || y <= 0) continue;
    a.push_back(x);
    b.push_back(y);
    ratios.push_back(peer_over_icom ? y / x : x / y);
  }
  std::string each;
  char text[16];
  for (const double r : ratios) {
    std::snprintf(text, sizeof text, "%.2f", r);
    each += (each.empty() ? "" : ", ") + std::string(text);
  }
  const double lo = ratios.empty() ? 0 : *std::min_element(ratios.begin(), ratios.end());
  const double hi = ratios.empty() ? 0 : *std::max_element(ratios.begin(), ratios.end());
  std::printf("| %s | %zu | %.1f | %.1f | %.2f | %.2f - %.2f | %s |\n", human(size).c_str(), ratios.size(),
              median_of(a), median_of(b), median_of(ratios), lo, hi, each.c_str());
  std::fflush(stdout);
}

// One table of pairs_row()s, one per size: `sides` names the two median columns, `ratio` the
// ratio's (icom / peer, or peer / icom with `peer_over_icom`).
template <typename Icom, typename Peer>
void pairs_table(const char* sides, const char* ratio, const std::vector<std::size_t>& sizes, int slices,
                 bool peer_over_icom, Icom&& icom, Peer&& peer) {
  std::printf(
      "| size | pairs | %s | %s, median of the pairs' ratios | its range (min - max) | ratios in pair order "
      "|\n",
      sides, ratio);
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const auto size : sizes)
    pairs_row(
        size, slices, peer_over_icom, [&] { return icom(size); }, [&] { return peer(size); });
}

// slices=N: icom and ddsperf (listener) round trips in turn, a ratio per pair; with
// throughput=on then the throughputs in turn the same way.
int sliced(const std::string& self, const std::string& ddsperf, const std::string& config, int id,
           const std::vector<std::size_t>& sizes, double seconds, int slices, bool throughput) {
  pairs_table(
      "icom rtt, median of the pairs' medians (us) | ddsperf listener rtt, same (us)",
      "icom / ddsperf listener", sizes, slices, false,
      [&](std::size_t size) { return icom_rtt(self, id, size, seconds).median_us; },
      [&](std::size_t size) {
        return ddsperf_rtt(ddsperf, config, id, size, seconds, "listener").median_us;
      });
  if (!throughput) return 0;
  std::printf("\n");
  pairs_table(
      "icom MB/s, median of the pairs | ddsperf MB/s, same", "ddsperf / icom", sizes, slices, true,
      [&](std::size_t size) { return icom_throughput(self, id, size, seconds).mb_per_s; },
      [&](std::size_t size) { return ddsperf_throughput(ddsperf, config, id, size, seconds).mb_per_s; });
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string self = "/proc/self/exe";
  if (const char* wait = std::getenv("BENCH_DDS_WAIT")) g_wait = icom::parse_wait_strategy(wait);
  if (const char* policy = std::getenv("BENCH_DDS_POLICY"))
    g_rtt_block = std::string(policy) != "keep_latest";
  if (const char* receive = std::getenv("BENCH_DDS_RECEIVE")) g_handler = std::string(receive) == "handler";
  if (const char* depth = std::getenv("BENCH_DDS_FLOOD_DEPTH"))
    g_flood_depth = static_cast<std::uint32_t>(std::max(1, std::atoi(depth)));
  if (argc >= 3 && std::string(argv[1]) == "pong") return pong(std::atoi(argv[2]));
  if (argc >= 4 && std::string(argv[1]) == "sink") return sink(std::atoi(argv[2]), std::atof(argv[3]));
  if (argc == 2 && std::string(argv[1]) == "config") {  // what ddsperf gets as CYCLONEDDS_URI
    std::printf("%s\n", icom::cyclone_config(icom::DdsSettings{}).c_str());
    return 0;
  }
  std::string self_path(4096, '\0');
  const ssize_t n = ::readlink("/proc/self/exe", self_path.data(), self_path.size() - 1);
  self_path.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  double seconds = 2;
  std::string ddsperf = "ddsperf";
  std::vector<std::size_t> sizes = {64, 4096, 65536, 1500000, 9u << 20};
  std::string command = "bench_dds";
  bool throughput = true;
  int slices = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    command += " " + arg;
    if (arg.rfind("seconds=", 0) == 0)
      seconds = std::atof(arg.c_str() + 8);
    else if (arg == "policy=keep_latest" || arg == "policy=block") {
      g_rtt_block = arg == "policy=block";
      ::setenv("BENCH_DDS_POLICY", arg.c_str() + 7, 1);
    } else if (arg == "receive=handler" || arg == "receive=receive") {
      g_handler = arg == "receive=handler";
      ::setenv("BENCH_DDS_RECEIVE", arg.c_str() + 8, 1);  // the pong child too
    } else if (arg == "throughput=off" || arg == "throughput=on")
      throughput = arg == "throughput=on";
    else if (arg.rfind("ddsperf=", 0) == 0)
      ddsperf = arg.substr(8);
    else if (arg.rfind("slices=", 0) == 0)
      slices = std::max(1, std::atoi(arg.c_str() + 7));
    else if (arg.rfind("flood_depth=", 0) == 0) {
      g_flood_depth = static_cast<std::uint32_t>(std::max(1, std::atoi(arg.c_str() + 12)));
      ::setenv("BENCH_DDS_FLOOD_DEPTH", arg.c_str() + 12, 1);  // the sink child too
    } else if (arg.rfind("wait=", 0) == 0) {
      g_wait = icom::parse_wait_strategy(arg.substr(5));
      ::setenv("BENCH_DDS_WAIT", arg.c_str() + 5, 1);  // the pong and sink children too
    } else if (arg.rfind("sizes=", 0) == 0) {
      sizes.clear();
      std::string list = arg.substr(6);
      for (std::size_t pos = 0; pos < list.size();) {
        const auto comma = list.find(',', pos);
        sizes.push_back(std::stoull(list.substr(pos, comma - pos)));
        pos = comma == std::string::npos ? list.size() : comma + 1;
      }
    }
  }
  const int id = static_cast<int>(::getpid() % 233);
  ::unsetenv("CYCLONEDDS_URI");
  const std::string config = icom::cyclone_config(icom::DdsSettings{});
  std::printf("`%s` (domain %d; ddsperf with CYCLONEDDS_URI = icom's default configuration)\n\n",
              command.c_str(), id);
  if (slices > 1) return sliced(self_path, ddsperf, config, id, sizes, seconds, slices, throughput);
  std::printf(
      "| size | icom rtt median / mean (us) | ddsperf listener rtt median / mean (us) | icom / ddsperf "
      "listener | ddsperf waitset rtt median / mean (us) | icom / ddsperf waitset | futex hand-off (us) | "
      "icom one-way (us) | icom samples/s | icom MB/s | ddsperf samples/s | ddsperf MB/s | throughput "
      "ratio |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (const auto size : sizes) {
    const Rtt a = icom_rtt(self_path, id, size, seconds);
    const Rtt b = ddsperf_rtt(ddsperf, config, id, size, seconds, "listener");
    const Rtt c = ddsperf_rtt(ddsperf, config, id, size, seconds, "waitset");
    // The price of one thread hand-off here and now: an icom reader adds one per hop.
    const double futex_us = bench::thread_handoff(bench::Wake::futex, 5000, false).median_ns / 1000.0;
    const Rate ra = throughput ? icom_throughput(self_path, id, size, seconds) : Rate{};
    const Rate rb = throughput ? ddsperf_throughput(ddsperf, config, id, size, seconds) : Rate{};
    std::printf(
        "| %s | %.1f / %.1f | %.1f / %.1f | %.2f | %.1f / %.1f | %.2f | %.1f | %.1f | %.0f | %.0f | %.0f | "
        "%.0f | %.2f |\n",
        human(size).c_str(), a.median_us, a.mean_us, b.median_us, b.mean_us,
        b.median_us > 0 ? a.median_us / b.median_us : 0, c.median_us, c.mean_us,
        c.median_us > 0 ? a.median_us / c.median_us : 0, futex_us, a.median_us / 2, ra.samples_per_s,
        ra.mb_per_s, rb.samples_per_s, rb.mb_per_s, ra.mb_per_s > 0 ? rb.mb_per_s / ra.mb_per_s : 0);
    std::fflush(stdout);
  }
  return 0;
}
