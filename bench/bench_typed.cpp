// bench_typed: generated (IDL) message types against fixed-size messages of the same byte size,
// on inproc (two threads), shm and dds (two processes: this program started again), and icom's
// DDS transport against a plain Cyclone C program of the same IDL (bench_typed_cyclone).
//   messages: odom  = bench_msgs::msg::Odometry (bench/idl: Header + child_frame_id + Pose +
//                     Twist, ~200 B of CDR) against Fixed200, a trivially copyable 200-byte struct
//             cloud = sensor_msgs::msg::PointCloud2 (x/y/z/rgb, 98304 points, 1.5 MiB) against
//                     a Frame whose payload is the cloud's CDR size
//   latency:  the writer holds the application's message; each send stamps CLOCK_MONOTONIC into
//             it (header.stamp; the fixed ones' own stamp) and publishes it (typed:
//             publish(const T&), i.e. copied on inproc, serialised on shm/dds; fixed: loaned and
//             filled with one memcpy); the reader subtracts the stamp once it holds the sample
//             (typed: decoded) and answers with a small Ack, after which the next one goes.
//             Fixed, typed (and on dds the Cyclone program) take turns in slices over the same
//             endpoints; each ratio is the median of the per-slice ratios of medians.
//   throughput: the writer publishes as fast as it can (policy block: nothing is dropped), the
//             reader counts for `seconds`.
// Usage: bench_typed [--quick] [seconds=1] [slices=5] [messages=odom,cloud]
//                    [transports=inproc,shm,dds]
// Prints Markdown tables with the command line and the floors measured in the same run.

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
#include <type_traits>
#include <vector>

#include <bench_msgs/msg/Odometry.hpp>
#include <icom/icom.hpp>
#include <sensor_msgs/msg/PointCloud2.hpp>

// The fixed-size counterpart of the ~200-byte Odometry: one block, copied as it is.
struct Fixed200 {
  std::int64_t stamp_ns;
  std::uint64_t number;
  std::byte rest[184];
};
static_assert(sizeof(Fixed200) == 200);
ICOM_MESSAGE(Fixed200, "bench::Fixed200");

struct Ack {
  std::int64_t latency_ns;
  std::uint64_t number;  // the stamp of the message answered
};
ICOM_MESSAGE(Ack, "bench::TypedAck");

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using Odometry = bench_msgs::msg::Odometry;
using PointCloud2 = sensor_msgs::msg::PointCloud2;

std::atomic<bool> stop_requested{false};
constexpr std::uint32_t kCloudPoints = 98304;  // x, y, z, rgb: 16 bytes each, 1.5 MiB

std::int64_t monotonic_ns() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1000000000 + now.tv_nsec;
}

builtin_interfaces::msg::Time to_time(std::int64_t ns) {
  return {static_cast<std::int32_t>(ns / 1000000000), static_cast<std::uint32_t>(ns % 1000000000)};
}
std::int64_t from_time(const builtin_interfaces::msg::Time& t) {
  return static_cast<std::int64_t>(t.sec) * 1000000000 + t.nanosec;
}

// The same frame names and point layout as bench_typed_cyclone (typed_cyclone_peer.c).
Odometry make_odometry() {
  Odometry m;
  m.header.frame_id = "map/robot_0/base_footprint/odometry_frame";
  m.child_frame_id = "robot_0/base_link/odometry_child_frame";
  m.pose.orientation.w = 1.0;
  m.twist.linear.x = 0.5;
  return m;
}

PointCloud2 make_cloud() {
  PointCloud2 m;
  m.header.frame_id = "map/robot_0/base_footprint/odometry_frame";
  m.height = 1;
  m.width = kCloudPoints;
  const char* names[] = {"x", "y", "z", "rgb"};
  for (std::uint32_t i = 0; i < 4; ++i) {
    sensor_msgs::msg::PointField field;
    field.name = names[i];
    field.offset = 4 * i;
    field.datatype = i < 3 ? 7 : 6;  // FLOAT32, UINT32
    field.count = 1;
    m.fields.push_back(field);
  }
  m.point_step = 16;
  m.row_step = 16 * kCloudPoints;
  m.data.assign(std::size_t{16} * kCloudPoints, 7);
  m.is_dense = true;
  return m;
}

std::size_t odometry_bytes() {
  return icom::idl::cdr_size(make_odometry());
}
std::size_t cloud_bytes() {
  return icom::idl::cdr_size(make_cloud());
}

// How each message is written and read; `bytes` is the fixed message's (and topic's) size.
template <class M>
struct Wire;

template <class T>
struct TypedWire {
  struct Source {
    T value;
    bool send(icom::Publisher<T>& pub, std::int64_t stamp) {
      value.header.stamp = to_time(stamp);
      return static_cast<bool>(pub.publish(value));  // copied (inproc) or serialised (shm, dds)
    }
  };
  static std::int64_t stamp(const icom::Sample<T>& s) { return from_time(s->header.stamp); }
};
template <>
struct Wire<Odometry> : TypedWire<Odometry> {
  static Source source(std::size_t) { return {make_odometry()}; }
  static std::size_t bytes() { return odometry_bytes(); }
};
template <>
struct Wire<PointCloud2> : TypedWire<PointCloud2> {
  static Source source(std::size_t) { return {make_cloud()}; }
  static std::size_t bytes() { return cloud_bytes(); }
};
template <>
struct Wire<Fixed200> {
  struct Source {
    Fixed200 value{};
    bool send(icom::Publisher<Fixed200>& pub, std::int64_t stamp) {
      auto loan = pub.loan();
      if (!loan) return false;
      **loan = value;  // the application's 200 bytes, one copy
      (*loan)->stamp_ns = stamp;
      return static_cast<bool>(pub.publish(std::move(*loan)));
    }
  };
  static Source source(std::size_t) { return {}; }
  static std::size_t bytes() { return sizeof(Fixed200); }
  static std::int64_t stamp(const icom::Sample<Fixed200>& s) { return s->stamp_ns; }
};
template <>
struct Wire<icom::Frame> {
  struct Source {
    std::vector<std::byte> bytes;
    bool send(icom::Publisher<icom::Frame>& pub, std::int64_t stamp) {
      auto loan = pub.loan(bytes.size());
      if (!loan) return false;
      std::memcpy(loan->payload().data(), bytes.data(), bytes.size());  // as an application fills it
      loan->header().timestamp_ns = stamp;
      return static_cast<bool>(pub.publish(std::move(*loan)));
    }
  };
  static Source source(std::size_t size) { return {std::vector<std::byte>(size, std::byte{7})}; }
  static std::size_t bytes() { return cloud_bytes(); }
  static std::int64_t stamp(const icom::Sample<icom::Frame>& s) { return s.header().timestamp_ns; }
};

// Calls f(std::type_identity<M>{}) for the message `kind` (odom|cloud), typed or fixed.
template <class F>
void with_message(const std::string& kind, bool typed, F&& f) {
  if (kind == "odom" && typed) f(std::type_identity<Odometry>{});
  if (kind == "odom" && !typed) f(std::type_identity<Fixed200>{});
  if (kind == "cloud" && typed) f(std::type_identity<PointCloud2>{});
  if (kind == "cloud" && !typed) f(std::type_identity<icom::Frame>{});
}

icom::TopicOptions topic(const std::string& name, icom::Transport transport, std::size_t max_payload) {
  icom::TopicOptions options;
  options.name = name;
  options.transport = transport;
  options.max_payload = max_payload;
  options.depth = 8;
  options.policy = icom::Policy::block;
  options.block_timeout = 5s;
  return options;
}

icom::DdsSettings dds_settings(int dds_domain) {
  icom::DdsSettings settings;
  settings.domain_id = dds_domain;
  return settings;
}

icom::Domain make_domain(const std::string& system, int dds_domain) {
  return icom::Domain(system, icom::Transport::shm, dds_settings(dds_domain));
}

// The reader of the latency pair: answers each message with its one-way latency.
template <class M>
void echo(icom::Domain& domain, icom::Transport transport, const std::string& tag,
          const std::atomic<bool>& stop) {
  auto messages = domain.subscriber<M>(topic("lat-" + tag, transport, Wire<M>::bytes()));
  auto acks = domain.publisher<Ack>(topic("ack-" + tag, transport, 64));
  while (!stop.load()) {
    auto sample = messages.receive(100ms);
    if (!sample) continue;
    const std::int64_t sent = Wire<M>::stamp(*sample);
    (void)acks.publish(Ack{monotonic_ns() - sent, static_cast<std::uint64_t>(sent)});
  }
}

struct Count {
  std::uint64_t messages = 0;
  double seconds = 0;
};
// The reader of the throughput pair: counts messages for `seconds` after the first.
template <class M>
Count sink(icom::Domain& domain, icom::Transport transport, const std::string& tag, double seconds,
           const std::atomic<bool>& stop) {
  auto messages = domain.subscriber<M>(topic("flood-" + tag, transport, Wire<M>::bytes()));
  Count count;
  Clock::time_point first{};
  while (!stop.load()) {
    auto sample = messages.receive(count.messages == 0 ? 10s : 3s);
    if (!sample) break;
    if (count.messages == 0) first = Clock::now();
    ++count.messages;
    if (std::chrono::duration<double>(Clock::now() - first).count() >= seconds) break;
  }
  count.seconds = std::chrono::duration<double>(Clock::now() - first).count();
  return count;
}

// The other end: a thread of this process (inproc) or a program started as another process.
class Peer {
 public:
  Peer(bool thread, const std::string& program, const std::vector<std::string>& args,
       std::function<std::string(const std::atomic<bool>&)> body) {
    if (thread) {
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
      std::vector<char*> argv{const_cast<char*>(program.c_str())};
      for (const auto& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
      argv.push_back(nullptr);
      ::execv(program.c_str(), argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    out_ = fds[0];
  }
  Peer(const Peer&) = delete;
  Peer& operator=(const Peer&) = delete;
  ~Peer() { (void)finish(); }
  bool running() {
    if (thread_.joinable()) return !finished_.load();
    if (pid_ <= 0 || reaped_) return false;
    if (::waitpid(pid_, &status_, WNOHANG) == 0) return true;
    reaped_ = true;
    return false;
  }
  // Waits for the other end to end by itself (a process) and returns what it printed.
  std::string wait() {
    if (pid_ > 0 && !reaped_) {
      ::waitpid(pid_, &status_, 0);
      reaped_ = true;
    }
    return finish();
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
      reaped_ = true;
    }
    std::string text;
    char buffer[512];
    ssize_t n;
    while ((n = ::read(out_, buffer, sizeof buffer)) > 0) text.append(buffer, static_cast<std::size_t>(n));
    ::close(out_);
    pid_ = -1;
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

struct Run {
  std::string self, system;
  int dds_domain = 0;
  icom::Domain* domain = nullptr;
};

// One latency pair kept for the whole cell; slice() measures for `seconds` and returns the
// one-way latencies (us) it saw.
class LatencyProbe {
 public:
  virtual ~LatencyProbe() = default;
  virtual std::vector<double> slice(double seconds) = 0;
};

template <class M>
class IcomProbe : public LatencyProbe {
 public:
  IcomProbe(const Run& run, icom::Transport transport, const std::string& kind, const std::string& tag)
      : peer_(transport == icom::Transport::inproc, run.self,
              {"echo", std::string(icom::to_string(transport)), run.system, std::to_string(run.dds_domain),
               tag, kind, std::is_same_v<M, Odometry> || std::is_same_v<M, PointCloud2> ? "typed" : "fixed"},
              [domain = run.domain, transport, tag](const std::atomic<bool>& stop) {
                echo<M>(*domain, transport, tag, stop);
                return std::string();
              }),
        messages_(run.domain->publisher<M>(topic("lat-" + tag, transport, Wire<M>::bytes()))),
        acks_(run.domain->subscriber<Ack>(topic("ack-" + tag, transport, 64))),
        source_(Wire<M>::source(Wire<M>::bytes())) {
    for (int i = 0; i < 1000 && !ready_; ++i) ready_ = send() && acks_.receive(20ms).ok();
  }
  std::vector<double> slice(double seconds) override {
    std::vector<double> samples;
    const auto until = Clock::now() + std::chrono::duration<double>(seconds);
    while (ready_ && Clock::now() < until) {
      if (!send()) continue;
      for (;;) {  // only this message's own Ack ends the measurement
        auto ack = acks_.receive(2s);
        if (!ack) {
          ready_ = false;
          break;
        }
        if ((*ack)->number != static_cast<std::uint64_t>(stamp_)) continue;
        samples.push_back(static_cast<double>((*ack)->latency_ns) / 1000.0);
        break;
      }
    }
    return samples;
  }

 private:
  bool send() {
    stamp_ = monotonic_ns();
    return source_.send(messages_, stamp_);
  }
  Peer peer_;
  icom::Publisher<M> messages_;
  icom::Subscriber<Ack> acks_;
  typename Wire<M>::Source source_;
  std::int64_t stamp_ = 0;
  bool ready_ = false;
};

// The plain Cyclone program: its echo runs for the whole cell, its writer once per slice.
class CycloneProbe : public LatencyProbe {
 public:
  CycloneProbe(const Run& run, const std::string& kind, const std::string& tag)
      : program_(run.self.substr(0, run.self.rfind('/') + 1) + "bench_typed_cyclone"),
        kind_(kind),
        domain_(std::to_string(run.dds_domain)),
        topic_("bench_typed_cyclone_" + std::to_string(::getpid()) + "_" + tag),  // DDS topic names: no '-'
        echo_(false, program_, {"echo", kind_, domain_, topic_}, nullptr) {}
  std::vector<double> slice(double seconds) override {
    Peer ping(false, program_, {"ping", kind_, domain_, topic_, std::to_string(seconds)}, nullptr);
    const std::string text = ping.wait();
    double median = 0, p99 = 0;
    unsigned long long count = 0;
    if (std::sscanf(text.c_str(), "%lf %lf %llu", &median, &p99, &count) != 3 || count == 0) return {};
    return {median};  // the writer reports its median (and p99) only
  }

 private:
  std::string program_, kind_, domain_, topic_;
  Peer echo_;
};

struct Rate {
  double per_s = 0;
};

template <class M>
Rate measure_throughput(const Run& run, icom::Transport transport, const std::string& kind, bool typed,
                        const std::string& tag, double seconds) {
  Peer peer(transport == icom::Transport::inproc, run.self,
            {"sink", std::string(icom::to_string(transport)), run.system, std::to_string(run.dds_domain), tag,
             kind, typed ? "typed" : "fixed", std::to_string(seconds)},
            [&](const std::atomic<bool>& stop) {
              const Count c = sink<M>(*run.domain, transport, tag, seconds, stop);
              return std::to_string(c.messages) + " " + std::to_string(c.seconds);
            });
  auto messages = run.domain->publisher<M>(topic("flood-" + tag, transport, Wire<M>::bytes()));
  auto source = Wire<M>::source(Wire<M>::bytes());
  const auto give_up = Clock::now() + std::chrono::duration<double>(seconds + 15);
  while (peer.running() && Clock::now() < give_up) (void)source.send(messages, monotonic_ns());
  const std::string text = peer.finish();
  unsigned long long count = 0;
  double elapsed = 0;
  if (std::sscanf(text.c_str(), "%llu %lf", &count, &elapsed) != 2 || elapsed <= 0) return {};
  return {static_cast<double>(count) / elapsed};
}

double median_of(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}
double p99_of(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, values.size() * 99 / 100)];
}

// One memcpy of `size` bytes between two warm buffers (median over many, in us).
double memcpy_us(std::size_t size) {
  std::vector<std::byte> from(size, std::byte{1}), to(size);
  const int batch = size < 65536 ? 1000 : 1;
  std::vector<double> times;
  const auto until = Clock::now() + 200ms;
  while (Clock::now() < until || times.size() < 5) {
    const auto start = Clock::now();
    for (int i = 0; i < batch; ++i) {
      std::memcpy(to.data(), from.data(), size);
      asm volatile("" : : "r"(to.data()) : "memory");
    }
    times.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count() / batch);
  }
  return median_of(times);
}

// The codec alone, in this process: serialising the message (cdr_write into a buffer) and
// decoding it into a new object (cdr_read, as a reader does), median in us.
struct CodecCost {
  double write_us = 0, read_us = 0;
};
template <class T>
CodecCost codec_us(const T& value) {
  std::vector<std::byte> body(icom::idl::cdr_size(value));
  std::vector<double> writes, reads;
  const auto until = Clock::now() + 200ms;
  while (Clock::now() < until || reads.size() < 5) {
    const int batch = body.size() < 65536 ? 100 : 1;
    auto start = Clock::now();
    for (int i = 0; i < batch; ++i) {
      std::size_t written = 0;
      (void)icom::idl::cdr_write(value, std::span<std::byte>(body), written);
      asm volatile("" : : "r"(body.data()) : "memory");
    }
    writes.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count() / batch);
    start = Clock::now();
    for (int i = 0; i < batch; ++i) {
      T out;
      (void)icom::idl::cdr_read(std::span<const std::byte>(body), out);
      asm volatile("" : : "r"(&out) : "memory");
    }
    reads.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count() / batch);
  }
  std::sort(writes.begin(), writes.end());
  std::sort(reads.begin(), reads.end());
  return {writes[writes.size() / 2], reads[reads.size() / 2]};
}

std::string human(std::size_t size) {
  char text[32];
  if (size >= 1000000)
    std::snprintf(text, sizeof text, "%.2f MB", static_cast<double>(size) / 1e6);
  else
    std::snprintf(text, sizeof text, "%zu B", size);
  return text;
}

// The other process: `echo|sink TRANSPORT SYSTEM DDS_DOMAIN TAG KIND typed|fixed [SECONDS]`.
int child(int argc, char** argv) {
  ::signal(SIGTERM, [](int) { stop_requested = true; });
  const std::string role = argv[1];
  const auto transport = icom::parse_transport(argv[2]);
  auto domain = make_domain(argv[3], std::atoi(argv[4]));
  const std::string tag = argv[5];
  int rc = 2;
  with_message(argv[6], std::string(argv[7]) == "typed", [&]<class M>(std::type_identity<M>) {
    if (role == "echo") {
      echo<M>(domain, transport, tag, stop_requested);
      rc = 0;
    } else if (role == "sink" && argc >= 9) {
      const Count c = sink<M>(domain, transport, tag, std::atof(argv[8]), stop_requested);
      std::printf("%llu %.6f\n", static_cast<unsigned long long>(c.messages), c.seconds);
      rc = 0;
    }
  });
  return rc;
}

std::string fixed3(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f", value);
  return text;
}

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  for (std::size_t pos = 0; pos < list.size();) {
    const auto comma = list.find(',', pos);
    out.push_back(list.substr(pos, comma - pos));
    pos = comma == std::string::npos ? list.size() : comma + 1;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 8 && (std::string(argv[1]) == "echo" || std::string(argv[1]) == "sink"))
    return child(argc, argv);
  std::string self(4096, '\0');
  const ssize_t n = ::readlink("/proc/self/exe", self.data(), self.size() - 1);
  self.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  double seconds = 1;
  int slices = 5;
  std::vector<std::string> kinds = {"odom", "cloud"};
  std::vector<std::string> transports = {"inproc", "shm", "dds"};
  std::string command = "bench_typed";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    command += " " + arg;
    if (arg == "--quick") {
      seconds = 0.2;
      slices = 3;
    } else if (arg.rfind("seconds=", 0) == 0) {
      seconds = std::atof(arg.c_str() + 8);
    } else if (arg.rfind("slices=", 0) == 0) {
      slices = std::max(1, std::atoi(arg.c_str() + 7));
    } else if (arg.rfind("messages=", 0) == 0) {
      kinds = split(arg.substr(9));
    } else if (arg.rfind("transports=", 0) == 0) {
      transports = split(arg.substr(11));
    } else {
      std::fprintf(stderr,
                   "bench_typed: unknown argument '%s' (usage: bench_typed [--quick] [seconds=S] [slices=N] "
                   "[messages=odom,cloud] [transports=inproc,shm,dds])\n",
                   arg.c_str());
      return 2;
    }
  }
  for (const auto& kind : kinds) {
    if (kind != "odom" && kind != "cloud") {
      std::fprintf(stderr, "bench_typed: unknown message '%s' (odom, cloud)\n", kind.c_str());
      return 2;
    }
  }
  const std::size_t odom_size = odometry_bytes();
  if (odom_size < 180 || odom_size > 220) {
    std::fprintf(stderr, "bench_typed: the Odometry's CDR body is %zu bytes, not 180 ... 220\n", odom_size);
    return 1;
  }
  ::unsetenv("CYCLONEDDS_URI");  // icom's default configuration: loopback
  Run run;
  run.self = self;
  run.dds_domain = static_cast<int>(::getpid() % 233);
  run.system = "bench-typed-" + std::to_string(::getpid());
  // The Cyclone program gets the configuration icom gives its own domain.
  ::setenv("BENCH_TYPED_CYCLONE_CONFIG", icom::cyclone_config(dds_settings(run.dds_domain)).c_str(), 1);
  auto domain = make_domain(run.system, run.dds_domain);
  run.domain = &domain;

  std::printf(
      "`%s` (%g s per slice, %d slices, %g s of throughput; DDS domain %d, icom's default loopback "
      "configuration, given to bench_typed_cyclone too)\n\n",
      command.c_str(), seconds, slices, seconds, run.dds_domain);
  std::printf(
      "Sizes (CDR body): Odometry %zu B against Fixed200 %zu B; PointCloud2 %s (%u points) against a "
      "Frame of the same payload.\n\n",
      odom_size, sizeof(Fixed200), human(cloud_bytes()).c_str(), kCloudPoints);
  std::printf(
      "| message | transport | one-way median (us) | p99 (us) | messages/s | typed vs fixed (median of "
      "slices) |\n");
  std::printf("|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  std::vector<std::string> summary, floors;
  bool failed = false;
  int cell = 0;
  for (const auto& kind : kinds) {
    const std::size_t bytes = kind == "odom" ? odom_size : cloud_bytes();
    const double copy_us = memcpy_us(bytes);
    const CodecCost codec = kind == "odom" ? codec_us(make_odometry()) : codec_us(make_cloud());
    floors.push_back("| " + std::string(kind == "odom" ? "Odometry" : "PointCloud2") + " | " + human(bytes) +
                     " | " + fixed3(copy_us) + " | " + fixed3(codec.write_us) + " | " +
                     fixed3(codec.read_us) + " |");
    for (const auto& name : transports) {
      const auto transport = icom::parse_transport(name);
      const std::string tag = std::to_string(cell++);
      std::unique_ptr<LatencyProbe> fixed, typed, cyclone;
      with_message(kind, false, [&]<class M>(std::type_identity<M>) {
        fixed = std::make_unique<IcomProbe<M>>(run, transport, kind, tag + "f");
      });
      with_message(kind, true, [&]<class M>(std::type_identity<M>) {
        typed = std::make_unique<IcomProbe<M>>(run, transport, kind, tag + "t");
      });
      if (transport == icom::Transport::dds) cyclone = std::make_unique<CycloneProbe>(run, kind, tag + "c");
      std::vector<double> all_fixed, all_typed, ratios, differences, cyclone_ratios, cyclone_medians;
      for (int s = 0; s < slices; ++s) {  // in turn, so that the machine's load falls on both
        auto f = fixed->slice(seconds);
        auto t = typed->slice(seconds);
        const double mf = median_of(f), mt = median_of(t);
        if (mf > 0 && mt > 0) {
          ratios.push_back(mt / mf);
          differences.push_back(mt - mf);
        }
        if (cyclone) {
          const double mc = median_of(cyclone->slice(seconds));
          if (mc > 0 && mt > 0) {
            cyclone_ratios.push_back(mt / mc);
            cyclone_medians.push_back(mc);
          }
        }
        all_fixed.insert(all_fixed.end(), f.begin(), f.end());
        all_typed.insert(all_typed.end(), t.begin(), t.end());
      }
      fixed.reset();
      typed.reset();
      cyclone.reset();
      Rate fixed_rate, typed_rate;
      with_message(kind, false, [&]<class M>(std::type_identity<M>) {
        fixed_rate = measure_throughput<M>(run, transport, kind, false, tag + "f", seconds);
      });
      with_message(kind, true, [&]<class M>(std::type_identity<M>) {
        typed_rate = measure_throughput<M>(run, transport, kind, true, tag + "t", seconds);
      });
      const std::string typed_name = kind == "odom" ? "Odometry (typed)" : "PointCloud2 (typed)";
      const std::string fixed_name = kind == "odom" ? "Fixed200" : "Frame";
      std::printf("| %s | %s | %.2f | %.2f | %.0f | |\n", fixed_name.c_str(), name.c_str(),
                  median_of(all_fixed), p99_of(all_fixed), fixed_rate.per_s);
      char verdict[256];
      if (transport == icom::Transport::shm)
        std::snprintf(verdict, sizeof verdict, "+%.2f us = %.2f memcpy of %s (%.3f us); x%.2f",
                      median_of(differences), copy_us > 0 ? median_of(differences) / copy_us : 0,
                      human(bytes).c_str(), copy_us, median_of(ratios));
      else
        std::snprintf(verdict, sizeof verdict, "x%.2f (+%.2f us); memcpy of %s: %.3f us", median_of(ratios),
                      median_of(differences), human(bytes).c_str(), copy_us);
      std::printf("| %s | %s | %.2f | %.2f | %.0f | %s |\n", typed_name.c_str(), name.c_str(),
                  median_of(all_typed), p99_of(all_typed), typed_rate.per_s, verdict);
      std::fflush(stdout);
      // A cell that measured nothing is a broken benchmark (the ctest runs --quick for this).
      if (all_fixed.empty() || all_typed.empty() || fixed_rate.per_s <= 0 || typed_rate.per_s <= 0 ||
          (transport == icom::Transport::dds && cyclone_ratios.empty())) {
        std::fprintf(stderr,
                     "bench_typed: %s on %s measured nothing (fixed %zu, typed %zu latencies; %.0f, %.0f "
                     "messages/s; %zu Cyclone slices)\n",
                     kind.c_str(), name.c_str(), all_fixed.size(), all_typed.size(), fixed_rate.per_s,
                     typed_rate.per_s, cyclone_ratios.size());
        failed = true;
      }
      if (transport == icom::Transport::dds) {
        char line[256];
        std::snprintf(line, sizeof line, "| %s | %.2f | %.2f | x%.2f | %zu |", typed_name.c_str(),
                      median_of(all_typed), median_of(cyclone_medians), median_of(cyclone_ratios),
                      cyclone_ratios.size());
        summary.push_back(line);
      }
    }
  }
  std::printf(
      "\nFloors in the same run (this process, warm buffers, median):\n\n| message | CDR body | one "
      "memcpy (us) | cdr_write (us) | cdr_read into a new object (us) |\n|---|---|---|---|---|\n");
  for (const auto& line : floors) std::printf("%s\n", line.c_str());
  if (!summary.empty()) {
    std::printf(
        "\nicom's DDS transport against plain Cyclone (bench_typed_cyclone: Cyclone's C API, idlc's C type "
        "of the same IDL, the same configuration and QoS), in turn slice by slice:\n\n");
    std::printf(
        "| message | icom one-way median (us) | Cyclone one-way median (us) | icom / Cyclone (median of "
        "slices) | slices |\n|---|---|---|---|---|\n");
    for (const auto& line : summary) std::printf("%s\n", line.c_str());
  }
  return failed ? 1 : 0;
}
