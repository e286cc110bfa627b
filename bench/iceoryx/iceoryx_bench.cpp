// bench_iceoryx: one-way latency of Eclipse iceoryx (2.0 C++ API) between two processes, the
// reference the icom benchmarks are compared with in the same run.
//
//   bench_iceoryx [--payloads 64,4096,...] [--iterations N] [--warmup N] [--mode waitset|polling|both]
//                 [--roudi PATH]
//
// The program starts its own iox-roudi (generated TOML config in a private temp dir), refuses to
// run next to another RouDi, and stops it at the end, also on failure or SIGINT/SIGTERM. Per mode
// it forks a sender ("ping", CPU 0) and a receiver ("pong", CPU 1); the parent never initialises an
// iceoryx runtime. Ping-pong: the sender loans a chunk of the payload size, writes steady_clock
// (CLOCK_MONOTONIC) nanoseconds into its first 8 bytes and publishes it; the receiver takes it,
// records now - timestamp, releases it and publishes an 8-byte pong; the sender waits for the pong
// before the next ping, so nothing queues. Only the timestamp is written: zero-copy, the payload
// itself is never touched. The first --warmup round trips per payload are not recorded.
//
// stdout: one line per (mode, payload): `iceoryx <mode> <payload_bytes> <median_ns> <p99_ns> <samples>`
// stderr: everything else.

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <dirent.h>
#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include "iceoryx_hoofs/log/logmanager.hpp"
#include "iceoryx_posh/mepoo/chunk_header.hpp"
#include "iceoryx_posh/popo/untyped_publisher.hpp"
#include "iceoryx_posh/popo/untyped_subscriber.hpp"
#include "iceoryx_posh/popo/wait_set.hpp"
#include "iceoryx_posh/runtime/posh_runtime.hpp"

#ifndef BENCH_IOX_ROUDI_DEFAULT
#define BENCH_IOX_ROUDI_DEFAULT "iox-roudi"
#endif

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// ---- fixed names of iceoryx 2.0 (RouDi's IPC channel, its locks, the management segment) -----
constexpr const char* kRoudiSocket = "/tmp/roudi";
constexpr const char* kRoudiLocks[] = {"/tmp/roudi.lock", "/tmp/iox-unique-roudi.lock"};
constexpr const char* kMgmtSegment = "iceoryx_mgmt";
constexpr const char* kRoudiReady = "RouDi is ready for clients";

constexpr auto kRoudiStartTimeout = 10s;
constexpr auto kRoudiStopTimeout = 15s;
constexpr auto kConnectTimeout = 10s;   // publisher/subscriber matching through RouDi
constexpr auto kMessageTimeout = 10s;   // one ping or pong
constexpr auto kChildTermTimeout = 5s;  // SIGTERM -> SIGKILL for the benchmark processes

volatile sig_atomic_t g_stop = 0;
// A benchmark process died without deregistering. iceoryx 2.0's RouDi asserts (aborts) when it
// shuts down with such a process still registered, so give its monitoring time to drop it.
bool g_child_died = false;
constexpr auto kRoudiMonitorDelay = 2500ms;  // > RouDi's keep-alive timeout (1.5 s)
extern "C" void on_signal(int) { g_stop = 1; }

enum class Mode { waitset, polling };
const char* name(Mode m) { return m == Mode::waitset ? "waitset" : "polling"; }

struct Options {
  std::vector<std::uint32_t> payloads{64, 4096, 65536, 1572864, 9437184};
  std::uint32_t iterations = 2000;
  std::uint32_t warmup = 100;
  std::vector<Mode> modes{Mode::waitset, Mode::polling};
  std::string roudi = BENCH_IOX_ROUDI_DEFAULT;
};

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

void note(const std::string& s) { std::fprintf(stderr, "bench_iceoryx: %s\n", s.c_str()); }

bool exists(const std::string& path) {
  struct stat st{};
  return lstat(path.c_str(), &st) == 0;
}

// ---- command line ------------------------------------------------------------------------------
[[noreturn]] void usage(int rc) {
  std::fprintf(rc == 0 ? stdout : stderr,
               "usage: bench_iceoryx [--payloads 64,4096,65536,1572864,9437184] [--iterations N (2000)]\n"
               "                     [--warmup N (100)] [--mode waitset|polling|both] [--roudi PATH]\n");
  std::exit(rc);
}

bool parse_u32(std::string_view s, std::uint32_t& out) {
  const auto* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && p == end && !s.empty();
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto value = [&]() -> std::string_view {
      if (i + 1 >= argc) { std::fprintf(stderr, "bench_iceoryx: %s needs a value\n", argv[i]); usage(2); }
      return argv[++i];
    };
    if (a == "-h" || a == "--help") usage(0);
    else if (a == "--payloads") {
      o.payloads.clear();
      std::string_view list = value();
      while (!list.empty()) {
        const auto comma = list.find(',');
        const auto item = list.substr(0, comma);
        std::uint32_t v = 0;
        constexpr std::uint32_t kMaxPayload = 64u << 20;  // keeps the shared memory reasonable
        if (!parse_u32(item, v) || v < sizeof(std::int64_t) || v > kMaxPayload) {
          std::fprintf(stderr, "bench_iceoryx: bad payload '%.*s' (8 .. %u bytes)\n",
                       static_cast<int>(item.size()), item.data(), kMaxPayload);
          usage(2);
        }
        o.payloads.push_back(v);
        list = comma == std::string_view::npos ? std::string_view{} : list.substr(comma + 1);
      }
      if (o.payloads.empty()) usage(2);
    } else if (a == "--iterations" || a == "--warmup") {
      std::uint32_t v = 0;
      if (!parse_u32(value(), v) || v > 100'000'000u || (a == "--iterations" && v == 0)) {
        std::fprintf(stderr, "bench_iceoryx: bad %s\n", argv[i - 1]);
        usage(2);
      }
      (a == "--iterations" ? o.iterations : o.warmup) = v;
    } else if (a == "--mode") {
      const auto m = value();
      if (m == "waitset") o.modes = {Mode::waitset};
      else if (m == "polling") o.modes = {Mode::polling};
      else if (m == "both") o.modes = {Mode::waitset, Mode::polling};
      else { std::fprintf(stderr, "bench_iceoryx: bad mode '%.*s'\n", static_cast<int>(m.size()), m.data()); usage(2); }
    } else if (a == "--roudi") {
      o.roudi = std::string(value());
    } else {
      std::fprintf(stderr, "bench_iceoryx: unknown argument '%s'\n", argv[i]);
      usage(2);
    }
  }
  return o;
}

// ---- RouDi ---------------------------------------------------------------------------------------
struct Pool { std::uint64_t size, count; };

// Chunk sizes cover payload + ChunkHeader (RouDi adds the header to `size`; the margin is slack).
// At most three ping chunks and three pong chunks are in use at a time (loaned, queued, held).
std::vector<Pool> plan_pools(const std::vector<std::uint32_t>& payloads) {
  std::vector<Pool> pools{{128, 64}, {8u << 10, 16}, {128u << 10, 16}, {2u << 20, 8}, {10u << 20, 6}};
  constexpr std::uint64_t kMargin = 256, kMiB = 1u << 20;
  const std::uint64_t largest = *std::max_element(payloads.begin(), payloads.end());
  if (largest + kMargin > pools.back().size) pools.push_back({(largest + kMargin + kMiB - 1) / kMiB * kMiB, 4});
  return pools;
}

std::string user_segment_name() {  // RouDi names the default segment after the writer group
  const group* g = getgrgid(getegid());
  return g ? g->gr_name : std::string{};
}

// Another RouDi (or a program with one built in) would own the fixed names; never touch it.
bool other_roudi_running(std::string& why) {
  if (DIR* d = opendir("/proc")) {
    while (const dirent* e = readdir(d)) {
      if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
      std::ifstream comm(std::string("/proc/") + e->d_name + "/comm");
      std::string c;
      if (std::getline(comm, c) && c == "iox-roudi") {
        why = std::string("iox-roudi is running (pid ") + e->d_name + ")";
        closedir(d);
        return true;
      }
    }
    closedir(d);
  }
  for (const char* lock : kRoudiLocks) {
    const int fd = open(lock, O_RDONLY | O_CLOEXEC);
    if (fd < 0) continue;
    const bool held = flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
    close(fd);  // also drops our probe lock
    if (held) { why = std::string(lock) + " is locked by a running RouDi"; return true; }
  }
  const int s = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (s >= 0) {
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, kRoudiSocket, sizeof addr.sun_path - 1);
    const bool listening = connect(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    close(s);
    if (listening) { why = std::string("something listens on ") + kRoudiSocket; return true; }
  }
  return false;
}

class Roudi {
 public:
  ~Roudi() { stop(); }

  bool start(const Options& o) {
    const char* tmp = std::getenv("TMPDIR");
    std::string templ = std::string(tmp && *tmp ? tmp : "/tmp") + "/iceoryx_bench.XXXXXX";
    if (!mkdtemp(templ.data())) { note(std::string("mkdtemp failed: ") + std::strerror(errno)); return false; }
    dir_ = templ;
    config_ = dir_ + "/roudi_config.toml";
    log_ = dir_ + "/roudi.log";

    std::uint64_t total = 0;
    std::ostringstream toml;
    toml << "# generated by bench_iceoryx\n[general]\nversion = 1\n\n[[segment]]\n";
    for (const Pool& p : plan_pools(o.payloads)) {
      toml << "\n[[segment.mempool]]\nsize = " << p.size << "\ncount = " << p.count << "\n";
      total += p.size * p.count;
    }
    { std::ofstream(config_) << toml.str(); }
    note("RouDi config " + config_ + ": user segment mempools " + std::to_string(total >> 20) + " MiB");

    log_fd_ = open(log_.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log_fd_ < 0) { note("cannot create " + log_ + ": " + std::strerror(errno)); return false; }
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) { note(std::string("fork failed: ") + std::strerror(errno)); return false; }
    if (pid_ == 0) {
      setpgid(0, 0);                         // a terminal's Ctrl-C reaches us, not RouDi: we stop it
      prctl(PR_SET_PDEATHSIG, SIGTERM);      // and it goes when we die, even by SIGKILL
      if (getppid() != parent) _exit(127);
      const int null = open("/dev/null", O_RDONLY | O_CLOEXEC);
      if (null < 0) _exit(127);
      dup2(null, 0); dup2(log_fd_, 1); dup2(log_fd_, 2);
      signal(SIGPIPE, SIG_DFL);
      sigset_t none; sigemptyset(&none); sigprocmask(SIG_SETMASK, &none, nullptr);
      // -k: RouDi's SIGTERM->SIGKILL delay for clients still registered at its shutdown.
      const char* argv[] = {o.roudi.c_str(), "-c", config_.c_str(), "-k", "2", nullptr};
      execvp(argv[0], const_cast<char* const*>(argv));
      std::fprintf(stderr, "exec %s: %s\n", argv[0], std::strerror(errno));
      _exit(127);
    }
    // Ready when it says so in its log; a clear error if it exits or takes too long.
    const auto deadline = Clock::now() + kRoudiStartTimeout;
    for (;;) {
      const std::string text = log_text();
      if (text.find(kRoudiReady) != std::string::npos) break;
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        note("iox-roudi (" + o.roudi + ") exited before it was ready; its output:\n" + text);
        return false;
      }
      if (g_stop) { note("interrupted while waiting for RouDi"); return false; }
      if (Clock::now() > deadline) {
        note("iox-roudi was not ready after " + std::to_string(kRoudiStartTimeout.count()) + " s; its output:\n" + text);
        return false;
      }
      std::this_thread::sleep_for(10ms);
    }
    note("iox-roudi ready (pid " + std::to_string(pid_) + ")");
    remove_dir();  // RouDi has read its config; its log lives on through log_fd_
    return true;
  }

  std::string log_text() const {
    std::string text;
    char buf[4096];
    ssize_t r;
    for (off_t off = 0; (r = pread(log_fd_, buf, sizeof buf, off)) > 0; off += r) text.append(buf, static_cast<std::size_t>(r));
    return text;
  }

  // SIGTERM, wait, SIGKILL; then remove whatever RouDi left (nothing after a clean exit; after a
  // SIGKILL or a crash its segments, socket and locks). Only ever for a RouDi we started after
  // checking that no other one was running.
  void stop() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      const auto deadline = Clock::now() + kRoudiStopTimeout;
      int status = 0;
      pid_t r = 0;
      while ((r = waitpid(pid_, &status, WNOHANG)) == 0 && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
      if (r == 0) {
        note("iox-roudi did not stop after SIGTERM, sending SIGKILL");
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
      } else if (r == pid_ && !(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
        note("iox-roudi exited with wait status " + std::to_string(status) + "; its output:\n" + log_text());
      }
      pid_ = -1;
      std::vector<std::string> left;
      for (const std::string& seg : {std::string(kMgmtSegment), user_segment_name()})
        if (!seg.empty() && exists("/dev/shm/" + seg)) { left.push_back("/dev/shm/" + seg); shm_unlink(seg.c_str()); }
      for (const char* f : {kRoudiSocket, kRoudiLocks[0], kRoudiLocks[1]})  // gone after a clean exit
        if (exists(f)) { left.push_back(f); unlink(f); }
      if (!left.empty()) {
        std::string l;
        for (const auto& s : left) l += " " + s;
        note("removed what RouDi left behind:" + l);
      }
    }
    remove_dir();
    if (log_fd_ >= 0) { close(log_fd_); log_fd_ = -1; }
  }

  void remove_dir() {
    if (dir_.empty()) return;
    unlink(config_.c_str());
    unlink(log_.c_str());
    rmdir(dir_.c_str());
    dir_.clear();
  }

 private:
  pid_t pid_ = -1;
  int log_fd_ = -1;
  std::string dir_, config_, log_;
};

// ---- the two benchmark processes ---------------------------------------------------------------
const iox::capro::ServiceDescription kPing{"IcomBench", "Latency", "ping"};
const iox::capro::ServiceDescription kPong{"IcomBench", "Latency", "pong"};

void child_setup(pid_t parent, int cpu, const char* role) {
  prctl(PR_SET_PDEATHSIG, SIGTERM);  // our handler turns it into a clean exit
  if (getppid() != parent) std::exit(1);
  dup2(STDERR_FILENO, STDOUT_FILENO);  // only the parent writes results to stdout
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  if (sched_setaffinity(0, sizeof set, &set) != 0)  // before initRuntime: its threads inherit it
    note(std::string(role) + ": cannot pin to CPU " + std::to_string(cpu) + ": " + std::strerror(errno));
}

void init_runtime(const std::string& runtime_name) {
  iox::log::LogManager::GetLogManager().SetDefaultLogLevel(iox::log::LogLevel::kWarn,
                                                           iox::log::LogLevelOutput::kHideLogLevel);
  iox::runtime::PoshRuntime::initRuntime(iox::RuntimeName_t(iox::cxx::TruncateToCapacity, runtime_name.c_str()));
}

template <typename Pred>
bool wait_until(Pred ready, const char* what) {
  const auto deadline = Clock::now() + kConnectTimeout;
  while (!ready()) {
    if (g_stop) return false;
    if (Clock::now() > deadline) { note(std::string("timed out waiting for ") + what); return false; }
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

// Next chunk of `sub`: blocking in the WaitSet (`ws`) or busy-polling take() (`ws == nullptr`).
const void* receive(iox::popo::UntypedSubscriber& sub, iox::popo::WaitSet<>* ws, const char* what) {
  const auto deadline = Clock::now() + kMessageTimeout;
  for (std::uint32_t spins = 1;; ++spins) {
    if (ws) ws->timedWait(iox::units::Duration::fromMilliseconds(100));  // returns at once while HAS_DATA
    auto taken = sub.take();
    if (!taken.has_error()) return taken.value();
    if (taken.get_error() != iox::popo::ChunkReceiveResult::NO_CHUNK_AVAILABLE) {
      note(std::string("take() of ") + what + " failed with error " + std::to_string(static_cast<int>(taken.get_error())));
      return nullptr;
    }
    if ((ws || spins % 1024 == 0) && (g_stop || Clock::now() > deadline)) {
      if (!g_stop) note(std::string("timed out waiting for ") + what);
      return nullptr;
    }
  }
}

void* loan(iox::popo::UntypedPublisher& pub, std::uint32_t bytes, const char* what) {
  auto loaned = pub.loan(bytes);
  if (loaned.has_error()) {
    note(std::string("loan(") + std::to_string(bytes) + ") for " + what + " failed with error " +
         std::to_string(static_cast<int>(loaned.get_error())));
    return nullptr;
  }
  return loaned.value();
}

iox::popo::SubscriberOptions subscriber_options() {
  iox::popo::SubscriberOptions so;
  so.queueCapacity = 4;  // ping-pong: never more than one queued
  so.historyRequest = 0;
  return so;
}

std::uint64_t sequence(std::size_t payload_index, std::uint32_t i) {
  return (static_cast<std::uint64_t>(payload_index) << 32) | i;
}

// Process A, CPU 0: pings with a timestamp, waits for each pong.
int run_sender(const Options& o, Mode mode, const std::string& runtime_name) {
  init_runtime(runtime_name);
  iox::popo::UntypedPublisher ping(kPing);
  iox::popo::UntypedSubscriber pong(kPong, subscriber_options());
  std::optional<iox::popo::WaitSet<>> ws;  // declared after `pong`, so destroyed before it
  if (mode == Mode::waitset) {
    ws.emplace();
    if (ws->attachState(pong, iox::popo::SubscriberState::HAS_DATA).has_error()) { note("attachState failed"); return 1; }
  }
  if (!wait_until([&] { return ping.hasSubscribers() && pong.getSubscriptionState() == iox::SubscribeState::SUBSCRIBED; },
                  "the receiver to connect"))
    return 1;
  iox::popo::WaitSet<>* wsp = ws ? &*ws : nullptr;
  for (std::size_t pi = 0; pi < o.payloads.size(); ++pi) {
    const std::uint32_t total = o.warmup + o.iterations;
    for (std::uint32_t i = 0; i < total; ++i) {
      void* chunk = loan(ping, o.payloads[pi], "ping");
      if (!chunk) return 1;
      const std::int64_t t0 = now_ns();
      std::memcpy(chunk, &t0, sizeof t0);
      ping.publish(chunk);
      const void* reply = receive(pong, wsp, "pong");
      if (!reply) return 1;
      std::uint64_t seq = 0;
      std::memcpy(&seq, reply, sizeof seq);
      pong.release(reply);
      if (seq != sequence(pi, i)) { note("pong out of sequence"); return 1; }
    }
  }
  return 0;
}

bool write_all(int fd, const void* data, std::size_t n) {
  const auto* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

// Process B, CPU 1: records now - timestamp of each ping, answers with a pong. Per payload it
// writes {payload, n, n latencies} (uint64, uint64, int64[n]) to `out`. At the end it stays until
// `release` reaches EOF (the parent closes it once the sender has exited), so our pong publisher
// outlives the sender's last take.
int run_receiver(const Options& o, Mode mode, const std::string& runtime_name, int out, int release) {
  init_runtime(runtime_name);
  iox::popo::UntypedSubscriber ping(kPing, subscriber_options());
  iox::popo::UntypedPublisher pong(kPong);
  std::optional<iox::popo::WaitSet<>> ws;
  if (mode == Mode::waitset) {
    ws.emplace();
    if (ws->attachState(ping, iox::popo::SubscriberState::HAS_DATA).has_error()) { note("attachState failed"); return 1; }
  }
  if (!wait_until([&] { return pong.hasSubscribers() && ping.getSubscriptionState() == iox::SubscribeState::SUBSCRIBED; },
                  "the sender to connect"))
    return 1;
  iox::popo::WaitSet<>* wsp = ws ? &*ws : nullptr;
  std::vector<std::int64_t> latencies(o.iterations);
  for (std::size_t pi = 0; pi < o.payloads.size(); ++pi) {
    const std::uint32_t total = o.warmup + o.iterations;
    for (std::uint32_t i = 0; i < total; ++i) {
      const void* chunk = receive(ping, wsp, "ping");
      if (!chunk) return 1;
      const std::int64_t t1 = now_ns();
      std::int64_t t0 = 0;
      std::memcpy(&t0, chunk, sizeof t0);
      const std::uint32_t size = iox::mepoo::ChunkHeader::fromUserPayload(chunk)->userPayloadSize();
      ping.release(chunk);
      if (size != o.payloads[pi]) { note("ping of " + std::to_string(size) + " bytes, expected " + std::to_string(o.payloads[pi])); return 1; }
      if (i >= o.warmup) latencies[i - o.warmup] = t1 - t0;
      void* reply = loan(pong, sizeof(std::uint64_t), "pong");
      if (!reply) return 1;
      const std::uint64_t seq = sequence(pi, i);
      std::memcpy(reply, &seq, sizeof seq);
      pong.publish(reply);
    }
    const std::uint64_t header[2] = {o.payloads[pi], latencies.size()};
    if (!write_all(out, header, sizeof header) || !write_all(out, latencies.data(), latencies.size() * sizeof(std::int64_t))) {
      note("cannot send the results to the parent");
      return 1;
    }
  }
  close(out);
  const auto deadline = Clock::now() + kMessageTimeout;
  while (!g_stop && Clock::now() < deadline) {
    pollfd pfd{release, POLLIN, 0};
    if (poll(&pfd, 1, 100) > 0) break;  // EOF (or anything): the sender is gone
  }
  return 0;
}

// Runs in a forked child; returns only through std::exit so that iceoryx's runtime (a static)
// deregisters from RouDi and removes its socket.
template <typename Body>
[[noreturn]] void child(pid_t parent, int cpu, const char* role, Body body) {
  int rc = 1;
  try {
    child_setup(parent, cpu, role);
    rc = body();
  } catch (const std::exception& e) {
    note(std::string(role) + ": " + e.what());
  }
  std::fflush(stderr);
  std::exit(rc);
}

// ---- parent: one mode ----------------------------------------------------------------------------
struct Summary { std::uint64_t payload, samples; std::int64_t min, median, p90, p99, p999, max; };

Summary summarise(std::uint64_t payload, std::vector<std::int64_t> v) {  // percentiles as bench/handoff_floor.cpp
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  auto at = [&](std::size_t permille) { return v[std::min(n - 1, n * permille / 1000)]; };
  return {payload, n, v.front(), v[n / 2], at(900), at(990), at(999), v.back()};
}

void terminate_children(std::vector<pid_t>& pids) {
  for (pid_t p : pids) kill(p, SIGTERM);
  const auto deadline = Clock::now() + kChildTermTimeout;
  while (!pids.empty()) {
    for (auto it = pids.begin(); it != pids.end();) {
      int status = 0;
      it = waitpid(*it, &status, WNOHANG) == *it ? pids.erase(it) : it + 1;
    }
    if (pids.empty()) break;
    if (Clock::now() > deadline) {
      for (pid_t p : pids) { kill(p, SIGKILL); waitpid(p, nullptr, 0); }
      g_child_died = true;
      pids.clear();
      break;
    }
    std::this_thread::sleep_for(10ms);
  }
}

bool run_mode(const Options& o, Mode mode) {
  int fds[2], release[2];  // results receiver -> parent; parent -> receiver: EOF once the sender is gone
  if (pipe2(fds, O_CLOEXEC) != 0) { note(std::string("pipe failed: ") + std::strerror(errno)); return false; }
  if (pipe2(release, O_CLOEXEC) != 0) {
    note(std::string("pipe failed: ") + std::strerror(errno));
    close(fds[0]); close(fds[1]);
    return false;
  }
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t parent = getpid();
  const std::string tag = std::string("iceoryx_bench_") + name(mode) + "_" + std::to_string(parent);
  std::vector<pid_t> pids;
  std::vector<std::string> runtimes;

  const pid_t rx = fork();
  if (rx == 0) {
    close(fds[0]);
    close(release[1]);
    child(parent, 1, "receiver",
          [&] { return run_receiver(o, mode, tag + "_rx_" + std::to_string(getpid()), fds[1], release[0]); });
  }
  if (rx > 0) { pids.push_back(rx); runtimes.push_back(tag + "_rx_" + std::to_string(rx)); }
  const pid_t tx = rx > 0 ? fork() : -1;
  if (tx == 0) {
    close(fds[0]);
    close(fds[1]);
    close(release[0]);
    close(release[1]);
    child(parent, 0, "sender", [&] { return run_sender(o, mode, tag + "_tx_" + std::to_string(getpid())); });
  }
  if (tx > 0) { pids.push_back(tx); runtimes.push_back(tag + "_tx_" + std::to_string(tx)); }
  close(fds[1]);
  close(release[0]);

  bool ok = tx > 0;
  if (!ok) note(std::string("fork failed: ") + std::strerror(errno));
  std::string data;
  // Collect the receiver's results until both children are gone; stop both if one fails.
  while (ok && !pids.empty()) {
    pollfd pfd{fds[0], POLLIN, 0};
    if (fds[0] >= 0 && poll(&pfd, 1, 100) > 0) {
      char buf[65536];
      const ssize_t r = read(fds[0], buf, sizeof buf);
      if (r > 0) data.append(buf, static_cast<std::size_t>(r));
      else if (r == 0) { close(fds[0]); fds[0] = -1; }
    } else if (fds[0] < 0) {
      std::this_thread::sleep_for(10ms);
    }
    for (auto it = pids.begin(); it != pids.end();) {
      int status = 0;
      if (waitpid(*it, &status, WNOHANG) != *it) { ++it; continue; }
      if (WIFSIGNALED(status)) g_child_died = true;
      if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
        note(std::string(*it == tx ? "sender" : "receiver") + " failed (wait status " + std::to_string(status) + ")");
        ok = false;
      }
      if (*it == tx && release[1] >= 0) { close(release[1]); release[1] = -1; }
      it = pids.erase(it);
    }
    if (g_stop) { note("interrupted"); ok = false; }
  }
  if (release[1] >= 0) close(release[1]);
  if (!pids.empty()) terminate_children(pids);
  if (fds[0] >= 0) {  // the rest of the results, if any
    char buf[65536];
    ssize_t r;
    while ((r = read(fds[0], buf, sizeof buf)) > 0) data.append(buf, static_cast<std::size_t>(r));
    close(fds[0]);
  }
  for (const auto& rt : runtimes)  // a child killed before it could deregister leaves its socket
    for (const std::string& f : {"/tmp/" + rt, "/tmp/" + rt + ".lock"})
      if (exists(f)) { note("removing " + f + " left by a killed child"); unlink(f.c_str()); }
  if (!ok) return false;

  std::vector<Summary> results;
  std::size_t pos = 0;
  while (pos + 2 * sizeof(std::uint64_t) <= data.size()) {
    std::uint64_t header[2];
    std::memcpy(header, data.data() + pos, sizeof header);
    pos += sizeof header;
    if (header[1] == 0 || pos + header[1] * sizeof(std::int64_t) > data.size()) break;
    std::vector<std::int64_t> v(header[1]);
    std::memcpy(v.data(), data.data() + pos, header[1] * sizeof(std::int64_t));
    pos += header[1] * sizeof(std::int64_t);
    results.push_back(summarise(header[0], std::move(v)));
  }
  if (results.size() != o.payloads.size() || pos != data.size()) {
    note("incomplete results from the receiver");
    return false;
  }
  for (const Summary& s : results)
    note(std::string(name(mode)) + " " + std::to_string(s.payload) + " B: min " + std::to_string(s.min) + " median " +
         std::to_string(s.median) + " p90 " + std::to_string(s.p90) + " p99 " + std::to_string(s.p99) + " p99.9 " +
         std::to_string(s.p999) + " max " + std::to_string(s.max) + " ns");
  for (const Summary& s : results)
    std::printf("iceoryx %s %llu %lld %lld %llu\n", name(mode), static_cast<unsigned long long>(s.payload),
                static_cast<long long>(s.median), static_cast<long long>(s.p99), static_cast<unsigned long long>(s.samples));
  std::fflush(stdout);
  return true;
}

std::string shm_listing() {
  std::string out;
  if (DIR* d = opendir("/dev/shm")) {
    while (const dirent* e = readdir(d))
      if (e->d_name[0] != '.') out += std::string(" ") + e->d_name;
    closedir(d);
  }
  return out.empty() ? " (empty)" : out;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);

  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  std::string why;
  if (other_roudi_running(why)) {
    note("another RouDi is already running: " + why + "; not interfering, stop it first");
    return 3;
  }
  const std::string shm_before = shm_listing();
  note("/dev/shm before:" + shm_before);
  if (exists(std::string("/dev/shm/") + kMgmtSegment)) note("stale /dev/shm/iceoryx_mgmt from an earlier RouDi; ours replaces it");

  int rc = 0;
  {
    Roudi roudi;
    if (!roudi.start(o)) {
      rc = 1;
    } else {
      for (Mode m : o.modes) {
        note(std::string("mode ") + name(m) + ": " + std::to_string(o.payloads.size()) + " payloads x (" +
             std::to_string(o.warmup) + " warm-up + " + std::to_string(o.iterations) + ") round trips");
        if (!run_mode(o, m)) { rc = 1; break; }
      }
    }
    if (g_child_died) {
      note("a benchmark process was killed; letting RouDi notice before stopping it");
      std::this_thread::sleep_for(kRoudiMonitorDelay);
    }
    roudi.stop();
  }
  note("/dev/shm after:" + shm_listing());
  if (g_stop) rc = 130;
  if (rc != 0) note("failed");
  return rc;
}
