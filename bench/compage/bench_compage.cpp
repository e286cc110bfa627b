// bench_compage: how long compage takes to start and stop a system, and to restart a killed
// process group, next to floors measured in the same run.
//
//  (a) 50 instances as threads of this process (compage::System, the bench_compage plugin):
//      begin -> every constructor done, every loop running, a pulse through every chain;
//      stop request -> every instance destroyed. Floors: 50 threads started and joined.
//  (b) 8 process groups with the real `compage run`: exec -> a pulse from every group at the
//      probes of the main process; SIGTERM -> the launcher's exit, then the shm directory checked.
//      Floors: fork+exec+wait of /bin/true (once, 8 at once); references: `compage --help`,
//      `compage validate` of the same file (once, 8 at once).
//  (c) a group with `restart = always` killed with SIGKILL while it publishes: kill -> first
//      pulse from the new process, the configured (doubling) backoff separated out, with the
//      launcher's log stamps for when it noticed the death and forked the new process.
//
// Every time stamp is CLOCK_MONOTONIC (steady_clock); the pulses carry their sender's stamps,
// so files and logs are only read, never used for timing.
//
// Usage: bench_compage [thread_reps=20] [group_reps=10] [restart_reps=15]

#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <spdlog/sinks/null_sink.h>

#include "compage/config.hpp"
#include "compage/registry.hpp"
#include "compage/system.hpp"
#include "icom/shm_names.hpp"
#include "pulse.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int group_count = 8;
constexpr int chain_count = 10;
constexpr int chain_length = 5;  // pulse, 3 x forward, probe: 10 x 5 = 50 instances

std::int64_t now_ns() {
  return Clock::now().time_since_epoch().count();
}
double ms(std::int64_t ns) {
  return static_cast<double>(ns) / 1e6;
}

struct Summary {
  double median = 0, min = 0, max = 0;
};
Summary summarise(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  const double median = n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
  return {median, v.front(), v.back()};
}

// ---- children: every one is killed on any error, and on SIGINT/SIGTERM to this program ----
constexpr int max_children = 64;
volatile sig_atomic_t child_pids[max_children];

void remember(pid_t pid) {
  for (auto& slot : child_pids) {
    if (slot == 0) {
      slot = pid;
      return;
    }
  }
}
void forget(pid_t pid) {
  for (auto& slot : child_pids) {
    if (slot == pid) slot = 0;
  }
}
// A launcher killed with SIGKILL takes its groups with it (PR_SET_PDEATHSIG) and its janitor
// unlinks their segments.
void kill_children() noexcept {
  for (auto& slot : child_pids) {
    const pid_t pid = slot;
    if (pid <= 0) continue;
    ::kill(pid, SIGKILL);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    slot = 0;
  }
}
volatile sig_atomic_t interrupted = 0;
// The first SIGINT/SIGTERM is noticed by the waiting loops, which throw: the normal error path
// then kills the children and removes the temporary files. A second one leaves at once.
extern "C" void on_signal(int) {
  if (interrupted != 0) {
    kill_children();  // kill and waitpid are async-signal-safe
    ::_exit(130);
  }
  interrupted = 1;
}
void check_interrupted() {
  if (interrupted != 0) throw std::runtime_error("interrupted");
}

struct TempDir {
  fs::path path;
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "bench_compage.XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

void write_file(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + file.string());
}
std::string read_file(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
std::string tail(const std::string& text, std::size_t n = 3000) {
  return text.size() <= n ? text : "..." + text.substr(text.size() - n);
}

/// fork + execv, output to `log` (or /dev/null), PR_SET_PDEATHSIG so that it dies with us.
pid_t spawn(const std::vector<std::string>& args, const std::optional<fs::path>& log) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const std::string out = log ? log->string() : "/dev/null";
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(fmt::format("fork: {}", std::strerror(errno)));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    const int in_fd = ::open("/dev/null", O_RDONLY);
    const int out_fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
    if (in_fd < 0 || out_fd < 0) ::_exit(127);
    ::dup2(in_fd, 0);
    ::dup2(out_fd, 1);
    ::dup2(out_fd, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  remember(pid);
  return pid;
}

/// Waits for `pid` to end (a pidfd: no polling delay in the figure); its wait status, or
/// nothing after `timeout` (the child is left running).
/// `interruptible`: throws once this program got SIGINT/SIGTERM (never while cleaning up).
std::optional<int> wait_exit(pid_t pid, Clock::duration timeout, bool interruptible = true) {
  const int fd = static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));
  if (fd >= 0) {
    pollfd p{fd, POLLIN, 0};
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left < 0) break;
      const int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)) + 1);
      if (r > 0) break;
      if (r < 0 && (errno != EINTR || interrupted != 0)) break;
    }
    ::close(fd);
  }
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      forget(pid);
      return status;
    }
    if (r < 0 && errno != EINTR)
      throw std::runtime_error(fmt::format("waitpid {}: {}", pid, std::strerror(errno)));
    if (Clock::now() >= deadline) return std::nullopt;
    if (interruptible) check_interrupted();
    std::this_thread::sleep_for(100us);
  }
}

std::string describe(int status) {
  if (WIFEXITED(status)) return fmt::format("exit code {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return fmt::format("signal {}", WTERMSIG(status));
  return fmt::format("status {}", status);
}

/// The parent pid of `pid`, or -1 when it is gone or a zombie.
pid_t live_parent_of(pid_t pid) {
  std::ifstream in(fmt::format("/proc/{}/stat", pid));
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto paren = stat.rfind(')');
  if (paren == std::string::npos || paren + 4 > stat.size()) return -1;
  std::istringstream fields(stat.substr(paren + 2));
  char state = 0;
  pid_t ppid = -1;
  fields >> state >> ppid;
  return state == 'Z' || state == 'X' ? -1 : ppid;
}

std::vector<std::string> segments_of(const std::string& system) {
  return icom::shm_segments(compage::icom_domain_name(system));
}

/// CLOCK_REALTIME minus CLOCK_MONOTONIC now: turns the launcher's wall-clock log stamps into
/// the monotonic time of the measurements.
std::int64_t realtime_offset_ns() {
  timespec mono{}, real{};
  ::clock_gettime(CLOCK_MONOTONIC, &mono);
  ::clock_gettime(CLOCK_REALTIME, &real);
  return (real.tv_sec - mono.tv_sec) * 1'000'000'000LL + (real.tv_nsec - mono.tv_nsec);
}

/// A launcher log line: its stamp ("[2026-12-13 11:40:01.123]", local time, ms) as monotonic
/// ns, and its text.
struct LogLine {
  std::int64_t monotonic_ns;
  std::string text;
};
std::vector<LogLine> launcher_lines(const std::string& log, std::int64_t offset_ns) {
  std::vector<LogLine> out;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find("[launcher/") == std::string::npos) continue;
    std::tm tm{};
    int millis = 0;
    if (std::sscanf(line.c_str(), "[%d-%d-%d %d:%d:%d.%d]", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
                    &tm.tm_min, &tm.tm_sec, &millis) != 7) {
      continue;
    }
    tm.tm_year -= 1900;
    tm.tm_mon -= 1;
    tm.tm_isdst = -1;
    const std::time_t seconds = std::mktime(&tm);
    out.push_back(
        {static_cast<std::int64_t>(seconds) * 1'000'000'000LL + millis * 1'000'000LL - offset_ns, line});
  }
  return out;
}
/// The stamp of the first launcher line holding every one of `needles`, or nothing.
std::optional<std::int64_t> logged_at(const std::vector<LogLine>& lines,
                                      const std::vector<std::string>& needles) {
  for (const auto& l : lines) {
    if (std::all_of(needles.begin(), needles.end(),
                    [&](const auto& n) { return l.text.find(n) != std::string::npos; })) {
      return l.monotonic_ns;
    }
  }
  return std::nullopt;
}

// ---- floors --------------------------------------------------------------------------------
/// fork + execv("/bin/true") + waitpid, the way the launcher starts a group; median of `n`.
double process_floor_ms(int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) {
    const auto t0 = now_ns();
    const pid_t pid = spawn({"/bin/true"}, std::nullopt);
    const auto status = wait_exit(pid, 10s);
    if (!status || !WIFEXITED(*status) || WEXITSTATUS(*status) != 0)
      throw std::runtime_error("/bin/true failed");
    v.push_back(ms(now_ns() - t0));
  }
  return summarise(v).median;
}

struct ThreadFloor {
  double start_ms = 0;  ///< creation of the first -> the last one running
  double stop_ms = 0;   ///< stop flag set -> all joined
};
/// `n` threads; `sequential`: each started only once the one before runs (as compage
/// constructs instances one after another, each in its own thread), else all at once.
ThreadFloor thread_floor(int n, bool sequential) {
  std::vector<std::int64_t> running(static_cast<std::size_t>(n));
  std::mutex mutex;
  std::condition_variable started_cv, stop_cv;
  int started = 0;
  bool stop = false;
  std::vector<std::thread> threads;
  threads.reserve(static_cast<std::size_t>(n));
  const auto t0 = now_ns();
  for (int i = 0; i < n; ++i) {
    threads.emplace_back([&, i] {
      running[static_cast<std::size_t>(i)] = now_ns();
      std::unique_lock lock(mutex);
      ++started;
      started_cv.notify_all();
      stop_cv.wait(lock, [&] { return stop; });
    });
    if (sequential) {
      std::unique_lock lock(mutex);
      started_cv.wait(lock, [&] { return started == i + 1; });
    }
  }
  {
    std::unique_lock lock(mutex);
    started_cv.wait(lock, [&] { return started == n; });
  }
  const auto ready = *std::max_element(running.begin(), running.end());
  const auto t_stop = now_ns();
  {
    const std::scoped_lock lock(mutex);
    stop = true;
  }
  stop_cv.notify_all();
  for (auto it = threads.rbegin(); it != threads.rend(); ++it) it->join();
  return {ms(ready - t0), ms(now_ns() - t_stop)};
}

// ---- (a) 50 instances as threads of this process -------------------------------------------
std::string threads_ini(const std::string& system) {
  std::string ini = fmt::format("[system]\nname = {}\nstop_timeout = 2s\nprint_statistics = false\n", system);
  int slot = 0;
  for (int c = 0; c < chain_count; ++c) {
    ini +=
        fmt::format("[bench_pulse:pulse{}]\nslot = {}\ngroup = {}\nout.out = chain{}/s0\n", c, slot++, c, c);
    for (int s = 1; s < chain_length - 1; ++s) {
      ini += fmt::format("[bench_forward:fwd{}_{}]\nslot = {}\nin.in = chain{}/s{}\nout.out = chain{}/s{}\n",
                         c, s, slot++, c, s - 1, c, s);
    }
    ini += fmt::format("[bench_probe:probe{}]\nslot = {}\nin.in = chain{}/s{}\n", c, slot++, c,
                       chain_length - 2);
  }
  return ini;
}

void bench_threads(int reps, const fs::path& plugin) {
  auto& registry = compage::ComponentRegistry::global();
  registry.load(plugin);
  void* handle = ::dlopen(plugin.c_str(), RTLD_NOW | RTLD_NOLOAD);
  if (handle == nullptr) throw std::runtime_error("the plugin is not loaded: " + plugin.string());
  auto* get_log =
      reinterpret_cast<bench_compage::EventLog* (*)()>(::dlsym(handle, "bench_compage_event_log"));
  if (get_log == nullptr) throw std::runtime_error("no bench_compage_event_log in " + plugin.string());
  bench_compage::EventLog& events = *get_log();
  const int instances = chain_count * chain_length;
  const std::string system_name = fmt::format("bench-threads-{}", ::getpid());
  const std::string ini = threads_ini(system_name);
  auto sink = std::make_shared<spdlog::sinks::null_sink_mt>();

  std::vector<double> parse, constructed, loops, flow, start_returned, stop_all, last_destructor,
      floor_par_start, floor_seq_start, floor_stop, ratio_start, ratio_loops, ratio_stop;
  for (int r = 0; r < reps; ++r) {
    check_interrupted();
    const auto par = thread_floor(instances, false);
    const auto seq = thread_floor(instances, true);
    floor_par_start.push_back(par.start_ms);
    floor_seq_start.push_back(seq.start_ms);
    floor_stop.push_back(par.stop_ms);

    const auto p0 = now_ns();
    auto config = compage::parse_system_config(ini, "bench_threads.ini", registry);
    parse.push_back(ms(now_ns() - p0));
    if (static_cast<int>(config.instances.size()) != instances)
      throw std::runtime_error("expected 50 instances");

    events.reset();
    const auto t0 = now_ns();
    auto system = std::make_unique<compage::System>(std::move(config), sink);
    system->start();
    start_returned.push_back(ms(now_ns() - t0));
    const auto count_of = [&](bench_compage::EventKind kind, std::int64_t* latest) {
      const std::uint32_t n = std::min(events.count.load(), bench_compage::EventLog::capacity);
      int found = 0;
      for (std::uint32_t i = 0; i < n; ++i) {
        if (events.events[i].kind.load(std::memory_order_acquire) != kind) continue;
        ++found;
        if (latest != nullptr) *latest = std::max(*latest, events.events[i].ns);
      }
      return found;
    };
    const auto deadline = Clock::now() + 10s;
    while (count_of(bench_compage::EventKind::loop, nullptr) < instances ||
           count_of(bench_compage::EventKind::first_receive, nullptr) < chain_count) {
      if (Clock::now() > deadline) throw std::runtime_error("(a): not every loop ran within 10 s");
      std::this_thread::sleep_for(200us);
    }
    std::int64_t last_constructed = 0, last_loop = 0, last_flow = 0;
    count_of(bench_compage::EventKind::constructed, &last_constructed);
    count_of(bench_compage::EventKind::loop, &last_loop);
    count_of(bench_compage::EventKind::first_receive, &last_flow);
    constructed.push_back(ms(last_constructed - t0));
    loops.push_back(ms(last_loop - t0));
    flow.push_back(ms(last_flow - t0));
    std::this_thread::sleep_for(50ms);  // running: 10 kHz of pulses through 10 chains

    const auto t_stop = now_ns();
    system->request_stop();
    const auto report = system->stop();
    system.reset();
    const auto t_gone = now_ns();
    if (!report.clean()) throw std::runtime_error("(a): the system did not stop cleanly");
    std::int64_t last_destroyed = 0;
    if (count_of(bench_compage::EventKind::destroyed, &last_destroyed) != instances) {
      throw std::runtime_error("(a): not every instance was destroyed");
    }
    stop_all.push_back(ms(t_gone - t_stop));
    last_destructor.push_back(ms(last_destroyed - t_stop));
    ratio_start.push_back(constructed.back() / seq.start_ms);
    ratio_loops.push_back(loops.back() / seq.start_ms);
    ratio_stop.push_back(stop_all.back() / par.stop_ms);
  }

  fmt::print(
      "\n### (a) {} instances as threads of one process ({} chains pulse -> 3 x forward -> probe, "
      "inproc), {} runs\n\n",
      instances, chain_count, reps);
  fmt::print("| measure | median ms | min ms | max ms | median ratio to floor |\n|---|---|---|---|---|\n");
  const auto row = [](const char* what, const std::vector<double>& v, const std::string& ratio) {
    const auto s = summarise(v);
    fmt::print("| {} | {:.3f} | {:.3f} | {:.3f} | {} |\n", what, s.median, s.min, s.max, ratio);
  };
  const auto r = [](const std::vector<double>& v, const char* floor) {
    return fmt::format("{:.1f}x {}", summarise(v).median, floor);
  };
  row("parse + validate the .ini (parse_system_config, before begin)", parse, "-");
  row("begin -> every constructor done", constructed, r(ratio_start, "seq. threads"));
  row("begin -> every loop running", loops, r(ratio_loops, "seq. threads"));
  row("begin -> start() returned", start_returned, "-");
  row("begin -> a pulse through every chain", flow, "-");
  row("stop request -> last destructor ran", last_destructor, "-");
  row("stop request -> stop() returned and System destroyed", stop_all, r(ratio_stop, "join floor"));
  row("floor: 50 threads created at once, all running", floor_par_start, "-");
  row("floor: 50 threads created one after another, each waited for", floor_seq_start, "-");
  row("floor: 50 threads woken and joined", floor_stop, "-");
}

// ---- (b), (c): the real `compage run` ------------------------------------------------------
struct FirstPulse {
  int group = 0;
  pid_t pid = 0;
  std::int64_t loaded = 0, constructed = 0, loop = 0, sent = 0, received = 0;
};
struct ProbeFile {
  std::vector<std::int64_t> ready;
  std::vector<std::int64_t> probe_destroyed, pulse_destroyed;
  std::vector<FirstPulse> firsts;
};
ProbeFile read_probe(const fs::path& file) {
  ProbeFile out;
  std::istringstream in(read_file(file));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::string word;
    f >> word;
    if (word == "ready") {
      std::int64_t t = 0;
      if (f >> t) out.ready.push_back(t);
    } else if (word == "destroyed") {
      std::string what;
      f >> what;
      int group = 0;
      pid_t pid = 0;
      std::int64_t t = 0;
      if (what == "probe" && (f >> t)) out.probe_destroyed.push_back(t);
      if (what == "pulse" && (f >> group >> pid >> t)) out.pulse_destroyed.push_back(t);
    } else if (word == "first") {
      FirstPulse p;
      unsigned long long index = 0;
      if (f >> p.group >> p.pid >> index >> p.loaded >> p.constructed >> p.loop >> p.sent >> p.received) {
        out.firsts.push_back(p);
      }
    }
  }
  return out;
}

struct Paths {
  std::string compage;     // the compage executable
  std::string plugin_dir;  // where bench_compage_probe.so is
};

/// A running `compage run`; killed (with its groups, by PDEATHSIG) if not stopped by then.
class Launcher {
 public:
  Launcher(const Paths& paths, const fs::path& ini, const fs::path& log)
      : log_(log),
        started_ns_(now_ns()),
        pid_(spawn({paths.compage, "run", ini.string(), "-P", paths.plugin_dir}, log)) {}
  ~Launcher() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      (void)wait_exit(pid_, 10s, false);
    }
  }
  Launcher(const Launcher&) = delete;
  Launcher& operator=(const Launcher&) = delete;
  pid_t pid() const { return pid_; }
  std::int64_t terminated_ns() const { return terminated_ns_; }
  std::int64_t started_ns() const { return started_ns_; }
  std::string log() const { return tail(read_file(log_)); }
  std::string full_log() const { return read_file(log_); }
  /// SIGTERM, then its exit: ms, and the wait status.
  std::pair<double, int> terminate() {
    const auto t = now_ns();
    terminated_ns_ = t;
    if (::kill(pid_, SIGTERM) != 0) throw std::runtime_error("kill(SIGTERM) failed");
    const auto status = wait_exit(pid_, 30s);
    const auto took = ms(now_ns() - t);
    if (!status) throw std::runtime_error("compage run did not exit within 30 s of SIGTERM:\n" + log());
    pid_ = -1;
    return {took, *status};
  }

 private:
  fs::path log_;
  std::int64_t started_ns_;
  pid_t pid_;
  std::int64_t terminated_ns_ = 0;
};

template <class Pred>
ProbeFile wait_probe(const fs::path& file, Clock::duration timeout, const Launcher& launcher, Pred done,
                     const char* what) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    auto probe = read_probe(file);
    if (done(probe)) return probe;
    check_interrupted();
    if (Clock::now() > deadline) {
      throw std::runtime_error(
          fmt::format("timed out waiting for {}; compage log:\n{}", what, launcher.log()));
    }
    std::this_thread::sleep_for(1ms);
  }
}

/// `count` copies of `args` started at once (fork+exec one after another, as the launcher
/// does): ms until the last one exited; each must exit with 0.
double concurrent_ms(const std::vector<std::string>& args, int count, const std::optional<fs::path>& log) {
  std::vector<pid_t> pids;
  const auto t0 = now_ns();
  for (int i = 0; i < count; ++i) pids.push_back(spawn(args, log));
  bool ok = true;
  for (const pid_t pid : pids) {
    const auto status = wait_exit(pid, 30s);
    if (!status) {
      ::kill(pid, SIGKILL);
      (void)wait_exit(pid, 10s, false);
    }
    ok = ok && status && WIFEXITED(*status) && WEXITSTATUS(*status) == 0;
  }
  const auto took = ms(now_ns() - t0);
  if (!ok)
    throw std::runtime_error(args[0] + " " + args[1] + " failed:\n" + (log ? tail(read_file(*log)) : ""));
  return took;
}

/// `compage validate` of `ini` (exec, every plugin on the search path, parse, validate, exit),
/// `count` at once; median of `runs`.
double validate_ms(const Paths& paths, const fs::path& ini, const fs::path& log, int count, int runs) {
  std::vector<double> v;
  for (int i = 0; i < runs; ++i) {
    v.push_back(concurrent_ms({paths.compage, "validate", ini.string(), "-P", paths.plugin_dir}, count, log));
  }
  return summarise(v).median;
}

std::string groups_ini(const std::string& system, const fs::path& output) {
  std::string ini = fmt::format("[system]\nname = {}\nstop_timeout = 2s\n", system);
  for (int g = 0; g < group_count; ++g) {
    ini += fmt::format("[bench_pulse:pulse{}]\ngroup = {}\nout.out = g{}/pulse\nprocess = g{}\noutput = {}\n",
                       g, g, g, g, output.string());
    ini += fmt::format("[bench_probe:probe{}]\nin.in = g{}/pulse\noutput = {}\n", g, g, output.string());
  }
  return ini;
}

void bench_groups(int reps, const Paths& paths) {
  std::vector<double> help, validate8, floor_proc8, ratio_validate8, probes_gone, pulses_gone, forked,
      first_group, all_groups, probes_ready, loaded, constructed, loop, shutdown, validate, floor_proc,
      ratio_all, ratio_validate, ratio_shutdown;
  std::size_t segments_left = 0;
  for (int r = 0; r < reps; ++r) {
    check_interrupted();
    TempDir dir;
    const std::string system = fmt::format("bench-groups-{}-{}", ::getpid(), r);
    const auto output = dir.path / "probe.txt";
    const auto ini = dir.path / "groups.ini";
    write_file(ini, groups_ini(system, output));
    floor_proc.push_back(process_floor_ms(20));
    validate.push_back(validate_ms(paths, ini, dir.path / "validate.log", 1, 3));
    validate8.push_back(validate_ms(paths, ini, dir.path / "validate.log", group_count, 1));
    floor_proc8.push_back(concurrent_ms({"/bin/true"}, group_count, std::nullopt));
    {
      std::vector<double> v;
      for (int i = 0; i < 3; ++i) v.push_back(concurrent_ms({paths.compage, "--help"}, 1, std::nullopt));
      help.push_back(summarise(v).median);
    }

    Launcher launcher(paths, ini, dir.path / "run.log");
    const auto t0 = launcher.started_ns();
    const auto probe = wait_probe(
        output, 30s, launcher,
        [](const ProbeFile& p) {
          std::vector<bool> seen(group_count, false);
          for (const auto& f : p.firsts) {
            if (f.group >= 0 && f.group < group_count) seen[static_cast<std::size_t>(f.group)] = true;
          }
          return std::all_of(seen.begin(), seen.end(), [](bool b) { return b; });
        },
        "a pulse from every group");
    std::int64_t first = INT64_MAX, last = 0, last_loaded = 0, last_constructed = 0, last_loop = 0;
    for (const auto& f : probe.firsts) {
      first = std::min(first, f.received);
      last = std::max(last, f.received);
      last_loaded = std::max(last_loaded, f.loaded);
      last_constructed = std::max(last_constructed, f.constructed);
      last_loop = std::max(last_loop, f.loop);
    }
    first_group.push_back(ms(first - t0));
    all_groups.push_back(ms(last - t0));
    loaded.push_back(ms(last_loaded - t0));
    constructed.push_back(ms(last_constructed - t0));
    loop.push_back(ms(last_loop - t0));
    probes_ready.push_back(ms(*std::max_element(probe.ready.begin(), probe.ready.end()) - t0));
    if (segments_of(system).empty()) throw std::runtime_error("(b): no shm segment while the system runs");
    std::this_thread::sleep_for(200ms);
    const auto lines = launcher_lines(launcher.full_log(), realtime_offset_ns());
    if (const auto at =
            logged_at(lines, {fmt::format("process group 'g{}' started (pid", group_count - 1)})) {
      forked.push_back(ms(*at - t0));
    }

    const auto [took, status] = launcher.terminate();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      throw std::runtime_error(
          fmt::format("(b): compage run ended with {}:\n{}", describe(status), launcher.log()));
    }
    shutdown.push_back(took);
    const auto after = read_probe(output);
    if (after.probe_destroyed.size() != group_count || after.pulse_destroyed.size() != group_count) {
      throw std::runtime_error(fmt::format("(b): {} probes and {} pulses reported their destruction, not {}",
                                           after.probe_destroyed.size(), after.pulse_destroyed.size(),
                                           group_count));
    }
    const auto t_term = launcher.terminated_ns();
    probes_gone.push_back(
        ms(*std::max_element(after.probe_destroyed.begin(), after.probe_destroyed.end()) - t_term));
    pulses_gone.push_back(
        ms(*std::max_element(after.pulse_destroyed.begin(), after.pulse_destroyed.end()) - t_term));
    segments_left += segments_of(system).size();
    ratio_all.push_back(all_groups.back() / floor_proc.back());
    ratio_validate.push_back(all_groups.back() / validate.back());
    ratio_validate8.push_back(all_groups.back() / validate8.back());
    ratio_shutdown.push_back(took / floor_proc.back());
  }

  fmt::print(
      "\n### (b) {} process groups (one bench_pulse each, shm to {} probes in the main process), "
      "`compage run`, {} runs\n\n",
      group_count, group_count, reps);
  fmt::print("| measure | median ms | min ms | max ms | median ratio |\n|---|---|---|---|---|\n");
  const auto row = [](const char* what, const std::vector<double>& v, const std::string& ratio) {
    const auto s = summarise(v);
    fmt::print("| {} | {:.2f} | {:.2f} | {:.2f} | {} |\n", what, s.median, s.min, s.max, ratio);
  };
  row("exec -> main-process probes running", probes_ready, "-");
  row("exec -> launcher logged the last group's fork (log stamp, ms resolution)", forked, "-");
  row("exec -> plugin loaded in the last group", loaded, "-");
  row("exec -> constructor done in the last group", constructed, "-");
  row("exec -> loop running in the last group", loop, "-");
  row("exec -> first pulse received from the first group", first_group, "-");
  row("exec -> a pulse received from every group", all_groups,
      fmt::format("{:.1f}x true, {:.2f}x validate, {:.2f}x 8 validates", summarise(ratio_all).median,
                  summarise(ratio_validate).median, summarise(ratio_validate8).median));
  row("SIGTERM -> last probe destroyed (main process)", probes_gone, "-");
  row("SIGTERM -> last group's pulse destroyed", pulses_gone, "-");
  row("SIGTERM -> launcher exited (all reaped)", shutdown,
      fmt::format("{:.1f}x true", summarise(ratio_shutdown).median));
  row("floor: fork+exec+wait of /bin/true (median of 20 per run)", floor_proc, "-");
  row("floor: 8 x /bin/true started at once, until all exited", floor_proc8, "-");
  row("reference: `compage --help` (exec, its shared libraries, exit; median of 3)", help, "-");
  row("reference: `compage validate` of the same file (exec, plugins, parse, exit; median of 3)", validate,
      "-");
  row("reference: 8 x `compage validate` started at once, until all exited", validate8, "-");
  fmt::print(
      "\nshm segments of the system left in the shm directory after the launcher exited: {} (over {} runs)\n",
      segments_left, reps);
}

std::string restart_ini(const std::string& system, const fs::path& output, const std::string& backoff) {
  return fmt::format(
      "[system]\nname = {}\nstop_timeout = 2s\n"
      "[bench_pulse:pulse]\nout.out = victim/pulse\nprocess = victim\n"
      "[process:victim]\nrestart = always\nrestart_backoff = {}\nmax_restarts = 0\n"
      "[bench_probe:probe]\nin.in = victim/pulse\noutput = {}\n",
      system, backoff, output.string());
}

void bench_restart(int reps, const Paths& paths, std::chrono::milliseconds backoff) {
  TempDir dir;
  const std::string system = fmt::format("bench-restart-{}-{}", ::getpid(), backoff.count());
  const auto output = dir.path / "probe.txt";
  const auto ini = dir.path / "restart.ini";
  write_file(ini, restart_ini(system, output, fmt::format("{}ms", backoff.count())));
  const double floor = process_floor_ms(20);
  const double validate = validate_ms(paths, ini, dir.path / "validate.log", 1, 5);

  struct Row {
    double backoff, total, loaded, constructed, loop, rest;
    std::int64_t kill_ns;
    pid_t killed, restarted;
  };
  std::vector<Row> rows;
  Launcher launcher(paths, ini, dir.path / "run.log");
  auto probe = wait_probe(
      output, 30s, launcher, [](const ProbeFile& p) { return !p.firsts.empty(); }, "the first pulse");
  for (int r = 0; r < reps; ++r) {
    check_interrupted();
    const pid_t victim = probe.firsts.back().pid;
    const std::size_t seen = probe.firsts.size();
    std::this_thread::sleep_for(150ms);  // it publishes steadily
    if (live_parent_of(victim) != launcher.pid()) {
      throw std::runtime_error(
          fmt::format("(c): pid {} is not a live child of the launcher:\n{}", victim, launcher.log()));
    }
    const auto t_kill = now_ns();
    if (::kill(victim, SIGKILL) != 0) throw std::runtime_error("kill(SIGKILL) failed");
    // restart k (1-based) waits backoff * 2^(k-1), at most 30 s (compage/src/runtime/restart_rule.hpp)
    auto effective = std::chrono::duration<double, std::milli>(backoff) * (1 << std::min(r, 20));
    effective = std::min(effective, std::chrono::duration<double, std::milli>(30s));
    probe = wait_probe(
        output, 20s + std::chrono::duration_cast<Clock::duration>(effective), launcher,
        [&](const ProbeFile& p) { return p.firsts.size() > seen; }, "the restarted group's pulse");
    const auto& f = probe.firsts.back();
    if (f.pid == victim) throw std::runtime_error("(c): a pulse from the killed process after the kill");
    rows.push_back({effective.count(), ms(f.received - t_kill), ms(f.loaded - t_kill),
                    ms(f.constructed - t_kill), ms(f.loop - t_kill),
                    ms(f.received - t_kill) - effective.count(), t_kill, victim, f.pid});
  }
  const auto lines = launcher_lines(launcher.full_log(), realtime_offset_ns());
  const auto [took, status] = launcher.terminate();
  const auto left = segments_of(system).size();

  fmt::print("\n### (c) restart after SIGKILL, restart_backoff = {} ms (doubling per restart), {} kills\n\n",
             backoff.count(), reps);
  fmt::print("ms after the kill; noticed / forked: the launcher's log stamps (ms resolution)\n\n");
  fmt::print(
      "| kill | effective backoff | noticed | forked | plugin loaded | constructed | loop | "
      "first pulse received | minus backoff | fork -> pulse |\n|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<double> total, rest, noticed_v, process_v;
  const auto cell = [](std::optional<double> v) { return v ? fmt::format("{:.0f}", *v) : std::string("-"); };
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& x = rows[i];
    std::optional<double> noticed, forked;
    if (const auto at =
            logged_at(lines, {fmt::format("(pid {}) was killed by signal 9", x.killed), "restarting"})) {
      noticed = ms(*at - x.kill_ns);
      noticed_v.push_back(*noticed);
    }
    if (const auto at = logged_at(lines, {fmt::format("started (pid {})", x.restarted)})) {
      forked = ms(*at - x.kill_ns);
      process_v.push_back(x.total - *forked);
    }
    fmt::print("| {} | {:.0f} | {} | {} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {} |\n", i + 1,
               x.backoff, cell(noticed), cell(forked), x.loaded, x.constructed, x.loop, x.total, x.rest,
               forked ? fmt::format("{:.1f}", x.total - *forked) : std::string("-"));
    total.push_back(x.total);
    rest.push_back(x.rest);
  }
  const auto t = summarise(total);
  const auto s = summarise(rest);
  fmt::print(
      "\nkill -> first pulse: median {:.2f} ms, max {:.2f} ms; without the backoff: median {:.2f} ms, "
      "max {:.2f} ms = {:.1f}x / {:.1f}x the fork+exec+wait of /bin/true ({:.2f} ms), {:.2f}x / {:.2f}x "
      "`compage validate` ({:.2f} ms)\n",
      t.median, t.max, s.median, s.max, s.median / floor, s.max / floor, floor, s.median / validate,
      s.max / validate, validate);
  if (!noticed_v.empty() && !process_v.empty()) {
    fmt::print(
        "kill -> launcher noticed: median {:.0f} ms, max {:.0f} ms (it polls every 10 ms); launcher's fork "
        "-> "
        "first pulse: median {:.1f} ms, max {:.1f} ms (log stamps: +-1 ms)\n",
        summarise(noticed_v).median, summarise(noticed_v).max, summarise(process_v).median,
        summarise(process_v).max);
  }
  fmt::print("then SIGTERM -> exit {:.2f} ms ({}), shm segments left: {}\n", took, describe(status), left);
  if (left != 0) throw std::runtime_error("(c): shm segments left behind");
}

std::string load_average() {
  std::string text = read_file("/proc/loadavg");
  const auto third = text.find(' ', text.find(' ', text.find(' ') + 1) + 1);
  return third == std::string::npos ? text : text.substr(0, third);
}

}  // namespace

int main(int argc, char** argv) {
  const int thread_reps = argc > 1 ? std::atoi(argv[1]) : 20;
  const int group_reps = argc > 2 ? std::atoi(argv[2]) : 10;
  const int restart_reps = argc > 3 ? std::atoi(argv[3]) : 15;
  if (thread_reps < 0 || group_reps < 0 || restart_reps < 0) {
    std::fprintf(stderr, "usage: bench_compage [thread_reps=20] [group_reps=10] [restart_reps=15]\n");
    return 2;
  }
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  const Paths paths{BENCH_COMPAGE_EXECUTABLE, fs::path(BENCH_COMPAGE_PLUGIN).parent_path().string()};
  try {
    fmt::print("bench_compage: {} CPUs, compage {}, plugin dir {}\n", std::thread::hardware_concurrency(),
               paths.compage, paths.plugin_dir);
    fmt::print("load average at the start: {}\n", load_average());
    fmt::print("plugins on compage's default search path:");
    for (const auto& dir : compage::default_plugin_search_path()) {
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(dir, ec)) {
        if (e.path().extension() == ".so") fmt::print(" {}", e.path().filename().string());
      }
    }
    fmt::print("\n");
    if (thread_reps > 0) bench_threads(thread_reps, BENCH_COMPAGE_PLUGIN);
    if (group_reps > 0) bench_groups(group_reps, paths);
    if (restart_reps > 0) {
      bench_restart(restart_reps, paths, 0ms);  // the minimum restart_backoff allowed
      bench_restart(std::min(restart_reps, 6), paths, 20ms);
    }
    fmt::print("\nload average at the end: {}\n", load_average());
  } catch (const std::exception& e) {
    kill_children();
    std::fprintf(stderr, "bench_compage: error: %s\n", e.what());
    return 1;
  }
  kill_children();
  return 0;
}
