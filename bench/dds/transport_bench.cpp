// bench_transports: the same component pair switched between inproc, shm and dds by
// configuration only. One writer and one reader, created through icom::Domain with the same
// TopicOptions except `transport`; inproc: two threads of one process (what inproc means),
// shm and dds: two processes (this program started again as the reader).
//   latency: the writer stamps CLOCK_MONOTONIC into the frame header and publishes a loaned
//            frame; the reader subtracts the stamp on arrival and returns the figure in a
//            small acknowledgement, after which the next frame goes (nothing queues)
//   throughput: the writer fills each loaned frame (memcpy, as an application writes it) and
//            publishes as fast as it can (policy block: nothing is dropped), the reader counts
// Usage: bench_transports [seconds=1] [sizes=64,4096,65536,1500000] [wait=block]
// Prints a Markdown table with the command line; ratios are against inproc in the same run.

#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <icom/icom.hpp>

struct Ack {
  std::int64_t latency_ns;
  std::uint64_t number;  // the frame's header().sequence
};
ICOM_MESSAGE(Ack, "bench::Ack");

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::atomic<bool> stop_requested{false};
icom::WaitStrategy wait_strategy = icom::WaitStrategy::block;

std::int64_t monotonic_ns() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1000000000 + now.tv_nsec;
}

// Everything but `transport` is the same for every run: this is the configuration switch.
icom::TopicOptions topic(const std::string& name, icom::Transport transport, std::size_t max_payload) {
  icom::TopicOptions options;
  options.name = name;
  options.transport = transport;
  options.max_payload = max_payload;
  options.depth = 8;
  options.policy = icom::Policy::block;
  options.block_timeout = 5s;
  options.wait = wait_strategy;
  return options;
}

icom::Domain make_domain(const std::string& system, int dds_domain) {
  icom::DdsSettings settings;
  settings.domain_id = dds_domain;
  return icom::Domain(system, icom::Transport::shm, settings);
}

// The reader component of the latency pair: answers each frame with its one-way latency.
void echo(icom::Domain& domain, icom::Transport transport, const std::string& tag, std::size_t size,
          const std::atomic<bool>& stop) {
  auto frames = domain.subscriber<icom::Frame>(topic("lat-" + tag, transport, size));
  auto acks = domain.publisher<Ack>(topic("ack-" + tag, transport, 64));
  while (!stop.load()) {
    auto frame = frames.receive(100ms);
    if (!frame) continue;
    const std::int64_t latency = monotonic_ns() - frame->header().timestamp_ns;
    (void)acks.publish(Ack{latency, frame->header().sequence});
  }
}

// The reader component of the throughput pair: counts frames for `seconds` after the first.
struct Count {
  std::uint64_t frames = 0, bytes = 0;
  double seconds = 0;
};
Count sink(icom::Domain& domain, icom::Transport transport, const std::string& tag, std::size_t size,
           double seconds, const std::atomic<bool>& stop) {
  auto frames = domain.subscriber<icom::Frame>(topic("flood-" + tag, transport, size));
  Count count;
  Clock::time_point first{};
  while (!stop.load()) {
    auto frame = frames.receive(count.frames == 0 ? 10s : 3s);
    if (!frame) break;
    if (count.frames == 0) first = Clock::now();
    ++count.frames;
    count.bytes += frame->payload().size();
    if (std::chrono::duration<double>(Clock::now() - first).count() >= seconds) break;
  }
  count.seconds = std::chrono::duration<double>(Clock::now() - first).count();
  return count;
}

// The other end: a thread of this process (inproc) or this program started again (shm, dds).
class Peer {
 public:
  Peer(icom::Transport transport, const std::string& self, const std::vector<std::string>& args,
       std::function<std::string(const std::atomic<bool>&)> body) {
    if (transport == icom::Transport::inproc) {
      thread_ = std::thread([this, body] {
        output_ = body(stop_);
        finished_ = true;
      });
      return;
    }
    int fds[2];
    if (::pipe(fds) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[1], 1);
      ::close(fds[0]);
      std::vector<char*> argv{const_cast<char*>(self.c_str())};
      for (const auto& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
      argv.push_back(nullptr);
      ::execv(self.c_str(), argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    out_ = fds[0];
  }
  bool running() {
    if (thread_.joinable()) return !finished_.load();
    if (pid_ <= 0 || reaped_) return false;
    if (::waitpid(pid_, &status_, WNOHANG) == 0) return true;
    reaped_ = true;
    return false;
  }
  // Stops the other end (if still running) and returns what it printed / returned.
  std::string finish() {
    if (thread_.joinable()) {
      stop_ = true;
      thread_.join();
      return output_;
    }
    if (pid_ <= 0) return {};
    if (!reaped_) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, &status_, 0);
    }
    std::string text;
    char buffer[512];
    ssize_t n;
    while ((n = ::read(out_, buffer, sizeof buffer)) > 0) text.append(buffer, static_cast<std::size_t>(n));
    ::close(out_);
    return text;
  }

 private:
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> finished_{false};
  std::string output_;
  pid_t pid_ = -1;
  int out_ = -1;
  int status_ = 0;
  bool reaped_ = false;
};

struct Latency {
  double median_us = 0, p99_us = 0;
};

Latency measure_latency(icom::Domain& domain, icom::Transport transport, const std::string& self,
                        const std::string& system, int dds_domain, const std::string& tag, std::size_t size,
                        double seconds) {
  Peer peer(transport, self,
            {"echo", std::string(icom::to_string(transport)), system, std::to_string(dds_domain), tag,
             std::to_string(size)},
            [&](const std::atomic<bool>& stop) {
              echo(domain, transport, tag, size, stop);
              return std::string();
            });
  auto frames = domain.publisher<icom::Frame>(topic("lat-" + tag, transport, size));
  auto acks = domain.subscriber<Ack>(topic("ack-" + tag, transport, 64));
  // Each frame carries its number and only its own acknowledgement ends a measurement (a late
  // one from the warm-up would otherwise leave two frames in flight).
  std::uint64_t number = 0;
  auto send = [&] {
    auto loan = frames.loan(size);  // written in place; the payload's content is the application's
    if (!loan) return false;
    loan->header().sequence = ++number;
    loan->header().timestamp_ns = monotonic_ns();
    return static_cast<bool>(frames.publish(std::move(*loan)));
  };
  bool ready = false;
  for (int i = 0; i < 1000 && !ready; ++i) ready = send() && acks.receive(20ms).ok();
  std::vector<double> samples;
  const auto until = Clock::now() + std::chrono::duration<double>(seconds);
  while (ready && Clock::now() < until) {
    if (!send()) continue;
    for (;;) {
      auto ack = acks.receive(2s);
      if (!ack) break;
      if ((*ack)->number != number) continue;
      samples.push_back(static_cast<double>((*ack)->latency_ns) / 1000.0);
      break;
    }
  }
  (void)peer.finish();
  Latency latency;
  if (samples.empty()) return latency;
  std::sort(samples.begin(), samples.end());
  latency.median_us = samples[samples.size() / 2];
  latency.p99_us = samples[std::min(samples.size() - 1, samples.size() * 99 / 100)];
  return latency;
}

struct Rate {
  double frames_per_s = 0, mb_per_s = 0;
};

Rate measure_throughput(icom::Domain& domain, icom::Transport transport, const std::string& self,
                        const std::string& system, int dds_domain, const std::string& tag, std::size_t size,
                        double seconds) {
  Peer peer(transport, self,
            {"sink", std::string(icom::to_string(transport)), system, std::to_string(dds_domain), tag,
             std::to_string(size), std::to_string(seconds)},
            [&](const std::atomic<bool>& stop) {
              const Count c = sink(domain, transport, tag, size, seconds, stop);
              return std::to_string(c.frames) + " " + std::to_string(c.bytes) + " " +
                     std::to_string(c.seconds);
            });
  auto frames = domain.publisher<icom::Frame>(topic("flood-" + tag, transport, size));
  std::vector<std::byte> source(size, std::byte{7});
  const auto give_up = Clock::now() + std::chrono::duration<double>(seconds + 15);
  while (peer.running() && Clock::now() < give_up) {
    auto loan = frames.loan(size);
    if (!loan) continue;
    std::memcpy(loan->payload().data(), source.data(), size);  // as an application fills it
    (void)frames.publish(std::move(*loan));
  }
  const std::string text = peer.finish();
  unsigned long long count = 0, bytes = 0;
  double elapsed = 0;
  if (std::sscanf(text.c_str(), "%llu %llu %lf", &count, &bytes, &elapsed) != 3 || elapsed <= 0) return {};
  return {static_cast<double>(count) / elapsed, static_cast<double>(bytes) / elapsed / 1e6};
}

std::string human(std::size_t size) {
  if (size >= 1000000 && size % 1000000 == 0) return std::to_string(size / 1000000) + " MB";
  if (size >= 1000000) return std::to_string(static_cast<double>(size) / 1e6).substr(0, 3) + " MB";
  if (size >= 1024 && size % 1024 == 0) return std::to_string(size >> 10) + " KiB";
  return std::to_string(size) + " B";
}

// The other process: `echo|sink TRANSPORT SYSTEM DDS_DOMAIN TAG SIZE [SECONDS]`.
int child(int argc, char** argv) {
  ::signal(SIGTERM, [](int) { stop_requested = true; });
  const std::string role = argv[1];
  const auto transport = icom::parse_transport(argv[2]);
  auto domain = make_domain(argv[3], std::atoi(argv[4]));
  const std::string tag = argv[5];
  const std::size_t size = std::stoull(argv[6]);
  if (role == "echo") {
    echo(domain, transport, tag, size, stop_requested);
    return 0;
  }
  if (role == "sink" && argc >= 8) {
    const Count c = sink(domain, transport, tag, size, std::atof(argv[7]), stop_requested);
    std::printf("%llu %llu %.6f\n", static_cast<unsigned long long>(c.frames),
                static_cast<unsigned long long>(c.bytes), c.seconds);
    return 0;
  }
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (const char* wait = std::getenv("BENCH_TRANSPORTS_WAIT"))
    wait_strategy = icom::parse_wait_strategy(wait);
  if (argc >= 7 && (std::string(argv[1]) == "echo" || std::string(argv[1]) == "sink"))
    return child(argc, argv);
  std::string self(4096, '\0');
  const ssize_t n = ::readlink("/proc/self/exe", self.data(), self.size() - 1);
  self.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  double seconds = 1;
  std::vector<std::size_t> sizes = {64, 4096, 65536, 1500000};
  std::string command = "bench_transports";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    command += " " + arg;
    if (arg.rfind("seconds=", 0) == 0)
      seconds = std::atof(arg.c_str() + 8);
    else if (arg.rfind("wait=", 0) == 0) {
      wait_strategy = icom::parse_wait_strategy(arg.substr(5));
      ::setenv("BENCH_TRANSPORTS_WAIT", arg.c_str() + 5, 1);  // the other process too
    } else if (arg.rfind("sizes=", 0) == 0) {
      sizes.clear();
      const std::string list = arg.substr(6);
      for (std::size_t pos = 0; pos < list.size();) {
        const auto comma = list.find(',', pos);
        sizes.push_back(std::stoull(list.substr(pos, comma - pos)));
        pos = comma == std::string::npos ? list.size() : comma + 1;
      }
    }
  }
  ::unsetenv("CYCLONEDDS_URI");  // icom's default configuration: loopback
  const int dds_domain = static_cast<int>(::getpid() % 233);
  const std::string system = "bench-transports-" + std::to_string(::getpid());
  auto domain = make_domain(system, dds_domain);
  std::printf("`%s` (wait = %s; DDS domain %d, icom's default loopback configuration)\n\n", command.c_str(),
              std::string(icom::to_string(wait_strategy)).c_str(), dds_domain);
  std::printf(
      "| size | transport | one-way median (us) | p99 (us) | x inproc (median) | frames/s | MB/s | x inproc "
      "(MB/s) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  int cell = 0;
  for (const auto size : sizes) {
    Latency base_latency;
    Rate base_rate;
    for (const auto transport : {icom::Transport::inproc, icom::Transport::shm, icom::Transport::dds}) {
      const std::string tag = std::to_string(cell++);
      const Latency latency =
          measure_latency(domain, transport, self, system, dds_domain, tag, size, seconds);
      const Rate rate = measure_throughput(domain, transport, self, system, dds_domain, tag, size, seconds);
      if (transport == icom::Transport::inproc) {
        base_latency = latency;
        base_rate = rate;
      }
      std::printf("| %s | %s | %.2f | %.2f | %.1f | %.0f | %.0f | %.2f |\n", human(size).c_str(),
                  std::string(icom::to_string(transport)).c_str(), latency.median_us, latency.p99_us,
                  base_latency.median_us > 0 ? latency.median_us / base_latency.median_us : 0,
                  rate.frames_per_s, rate.mb_per_s,
                  base_rate.mb_per_s > 0 ? rate.mb_per_s / base_rate.mb_per_s : 0);
      std::fflush(stdout);
    }
  }
  return 0;
}
