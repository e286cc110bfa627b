// The real `compage` executable, run as a child process: help, list, config, validate, run
// with a duration, signals, failures and overrides, checked through exit codes, output and
// the event files of the test plugins.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "compage/config.hpp"
#include "compage/system.hpp"
#include "icom/shm_names.hpp"
#include "test_support.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using compage_test::eventually;
using compage_test::read_file;
using compage_test::TempDir;
using testing::ElementsAre;
using testing::HasSubstr;
using testing::Not;
using namespace std::chrono_literals;

struct Result {
  int exit_code = -1;   // -1 when killed by a signal
  int signal = 0;
  bool timed_out = false;
  std::string out;
  std::string err;
};

std::ostream& operator<<(std::ostream& os, const Result& r) {
  return os << "exit " << r.exit_code << (r.timed_out ? " (timed out)" : "") << "\n--- stdout:\n"
            << r.out << "--- stderr:\n"
            << r.err;
}

/// A running `compage` with its stdout and stderr going to files of the test's directory.
class Cli {
 public:
  Cli(const TempDir& dir, const std::vector<std::string>& args) {
    static int counter = 0;
    const std::string stem = "cli" + std::to_string(++counter);
    out_ = dir / (stem + ".out");
    err_ = dir / (stem + ".err");

    std::vector<std::string> argv_text = {COMPAGE_TEST_CLI};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    // The environment without COMPAGE_PLUGIN_PATH: plugins come from --plugin-path only.
    std::vector<char*> env;
    for (char** e = environ; *e != nullptr; ++e) {
      if (std::strncmp(*e, "COMPAGE_PLUGIN_PATH=", 20) != 0) env.push_back(*e);
    }
    env.push_back(nullptr);

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t none;
    sigemptyset(&none);
    sigset_t defaults;
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGINT);
    sigaddset(&defaults, SIGTERM);
    posix_spawnattr_setsigmask(&attributes, &none);
    posix_spawnattr_setsigdefault(&attributes, &defaults);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    const int rc = posix_spawn(&pid_, argv[0], &actions, &attributes, argv.data(), env.data());
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    if (rc != 0) {
      ADD_FAILURE() << "posix_spawn " << argv[0] << ": " << std::strerror(rc);
      pid_ = -1;
    }
  }
  ~Cli() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      (void)wait(10s);
    }
  }
  Cli(const Cli&) = delete;
  Cli& operator=(const Cli&) = delete;

  void signal(int sig) const { ASSERT_EQ(::kill(pid_, sig), 0); }
  pid_t pid() const { return pid_; }
  std::string err() const { return read_file(err_); }

  /// Waits for the exit; a child still running after `timeout` is killed and reported.
  Result wait(std::chrono::milliseconds timeout = 30s) {
    Result result;
    if (pid_ <= 0) return result;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (true) {
      const pid_t done = ::waitpid(pid_, &status, WNOHANG);
      if (done == pid_) break;
      if (std::chrono::steady_clock::now() > deadline) {
        result.timed_out = true;
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(5ms);
    }
    pid_ = -1;
    if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
    result.out = read_file(out_);
    result.err = read_file(err_);
    return result;
  }

 private:
  pid_t pid_ = -1;
  fs::path out_;
  fs::path err_;
};

class CliTest : public testing::Test {
 protected:
  TempDir dir;
  const fs::path events = dir / "events.txt";
  const std::string good = COMPAGE_TEST_GOOD_DIR;

  Result run(const std::vector<std::string>& args, std::chrono::milliseconds timeout = 30s) {
    Cli cli(dir, args);
    return cli.wait(timeout);
  }
  /// Writes a system file; @EVENTS@ stands for this test's event file.
  fs::path system_file(const std::string& name, std::string text) {
    const std::string placeholder = "@EVENTS@";
    for (auto at = text.find(placeholder); at != std::string::npos; at = text.find(placeholder)) {
      text.replace(at, placeholder.size(), compage_test::quoted(events));
    }
    return dir.write(name, text);
  }
  std::vector<std::string> named(const std::string& event) const { return compage_test::events_named(events, event); }
  // A file name, hence a system name, of this test alone: two runs of one system on a host
  // are refused, and tests run in parallel.
  static std::string run_ini(const std::string& stem) { return compage_test::unique(stem) + ".ini"; }
};

TEST_F(CliTest, HelpOfEveryCommandExitsZero) {
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"--help"}, {"run", "--help"}, {"validate", "--help"}, {"list", "--help"},
                                             {"config", "--help"}}) {
    const auto r = run(args);
    EXPECT_EQ(r.exit_code, 0) << args[0] << "\n" << r;
    EXPECT_THAT(r.out, HasSubstr("Usage")) << r;
  }
  EXPECT_THAT(run({"--help"}).out, HasSubstr("validate"));
  const auto r = run({"run", "--help"});
  EXPECT_THAT(r.out, HasSubstr("--set"));
  EXPECT_THAT(r.out, HasSubstr("--duration"));
  EXPECT_THAT(r.out, HasSubstr("--plugin-path"));
}

TEST_F(CliTest, VersionNamesTheAbi) {
  const auto r = run({"--version"});
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(r.out, HasSubstr("compage "));
  EXPECT_THAT(r.out, HasSubstr("(ABI "));
}

TEST_F(CliTest, BadCommandLinesExitTwo) {
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"frobnicate"}, {}, {"run"}, {"run", "a.ini", "--no-such-option"}, {"config"}}) {
    const auto r = run(args);
    EXPECT_EQ(r.exit_code, 2) << (args.empty() ? "(no arguments)" : args[0]) << "\n" << r;
    EXPECT_FALSE(r.err.empty()) << r;
  }
}

TEST_F(CliTest, ListShowsTheTestPluginsAndTheirComponents) {
  const auto r = run({"list", "--plugin-path", good});
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(r.out, HasSubstr("plugin search path:\n  " + good + "\n"));
  EXPECT_THAT(r.out, HasSubstr(fs::canonical(COMPAGE_TEST_GOOD_PLUGIN).string()));
  EXPECT_THAT(r.out, HasSubstr(fs::canonical(COMPAGE_TEST_MORE_PLUGIN).string()));
  EXPECT_THAT(r.out, testing::ContainsRegex("test_counter +periodic +periodic counter"));
  EXPECT_THAT(r.out, testing::ContainsRegex("test_worker +free-running +free-running worker that honours stop"));
  EXPECT_THAT(r.out, HasSubstr("test_ticker"));
  EXPECT_THAT(r.out, Not(HasSubstr("test_abi_mismatch")));
}

TEST_F(CliTest, ListReportsAPluginThatFailsToLoad) {
  const auto r = run({"list", "--plugin-path", COMPAGE_TEST_ABI_DIR});
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, HasSubstr(std::string(COMPAGE_TEST_ABI_PLUGIN) + ": plugin refused:"));
  EXPECT_THAT(r.err, HasSubstr("ABI version 999"));
}

TEST_F(CliTest, ConfigPrintsASectionThatValidates) {
  for (const char* name : {"test_all_types", "test_counter", "test_ticker", "compage_test_components"}) {
    const auto printed = run({"config", name, "--plugin-path", good});
    ASSERT_EQ(printed.exit_code, 0) << name << "\n" << printed;
    const auto file = dir.write(std::string(name) + ".ini", printed.out);
    const auto checked = run({"validate", file.string(), "--plugin-path", good});
    EXPECT_EQ(checked.exit_code, 0) << name << "\n" << printed.out << "\n" << checked;
    EXPECT_THAT(checked.out, HasSubstr(file.string() + ": ok: system '" + name + "'")) << checked;
  }
  const auto r = run({"config", "test_all_types", "--plugin-path", good});
  EXPECT_THAT(r.out, HasSubstr("[test_all_types:test_all_types]\n"));
  EXPECT_THAT(r.out, HasSubstr("\ndevice = /dev/null\n"));
}

// The reference `compage reference` prints (and docs/configuration.md holds) is the library's.
TEST_F(CliTest, ReferenceIsTheLibrarysBuiltinReference) {
  const auto r = run({"reference"});
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.out, compage::builtin_reference());
}

TEST_F(CliTest, ConfigOfAnUnknownComponent) {
  const auto r = run({"config", "test_countr", "--plugin-path", good});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_THAT(r.err, HasSubstr("no component or plugin named 'test_countr' (did you mean 'test_counter'?)"));
}

TEST_F(CliTest, ValidateAcceptsAGoodFile) {
  const auto file = system_file("good.ini", "[test_counter:c]\nrate_hz = 50\n[test_worker:w]\nreplicas = 2\n");
  const auto r = run({"validate", file.string(), "--plugin-path", good});
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(r.out, HasSubstr(file.string() + ": ok: system 'good' with 3 instances"));
  EXPECT_THAT(r.out, testing::ContainsRegex("c +test_counter +every 20ms"));
  EXPECT_THAT(r.out, testing::ContainsRegex("w#1 +test_worker +free-running"));
}

TEST_F(CliTest, ValidateRefusesABadFileNamingFileAndLine) {
  const auto file = system_file("bad.ini", "[test_worker:w]\niterations = 1\nitertions = 2\n");
  const auto r = run({"validate", file.string(), "--plugin-path", good});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_THAT(r.err, HasSubstr(file.string() + ":3: [test_worker:w] unknown key 'itertions' (did you mean 'iterations'?)"));
  EXPECT_THAT(r.out, Not(HasSubstr("ok")));
}

TEST_F(CliTest, ValidateOfAMissingFile) {
  const auto r = run({"validate", (dir / "absent.ini").string(), "--plugin-path", good});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_THAT(r.err, HasSubstr((dir / "absent.ini").string() + ": cannot open"));
}

TEST_F(CliTest, ValidateWithOverrides) {
  const auto file = system_file("sys.ini", "[test_worker:w]\niterations = 1\n");
  EXPECT_EQ(run({"validate", file.string(), "--plugin-path", good, "--set", "w.iterations=3"}).exit_code, 0);
  const auto bad = run({"validate", file.string(), "--plugin-path", good, "--set", "w.iterations=x"});
  EXPECT_EQ(bad.exit_code, 2) << bad;
  EXPECT_THAT(bad.err, HasSubstr("command line (--set w.iterations=x): [test_worker:w] iterations: 'x' is not an integer"));
  const auto unknown = run({"validate", file.string(), "--plugin-path", good, "-s", "v.iterations=3"});
  EXPECT_EQ(unknown.exit_code, 2) << unknown;
  EXPECT_THAT(unknown.err, HasSubstr("no instance 'v'"));
}

TEST_F(CliTest, RunForADuration) {
  const auto file = system_file(run_ini("timed"),
                                "[test_counter:c]\nrate_hz = 100\nevent_file = @EVENTS@\n"
                                "[test_recorder:r]\nevent_file = @EVENTS@\n");
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run({"run", file.string(), "--duration", "500ms", "--plugin-path", good});
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 500ms);
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(named("construct"), ElementsAre("c", "r"));
  EXPECT_THAT(named("destruct"), ElementsAre("r", "c"));
  EXPECT_THAT(r.err, HasSubstr("c: "));
  EXPECT_THAT(r.err, HasSubstr(" iterations, period mean"));  // statistics at shutdown
}

TEST_F(CliTest, RunWithAnOverrideOnTheCommandLine) {
  const auto file =
      system_file(run_ini("types"), "[test_all_types:types]\nevent_file = @EVENTS@\ndevice = /dev/null\n");
  const auto r = run({"run", file.string(), "--plugin-path", good, "--set", "types.count=7", "--set",
                      "types.tags=c", "--set", "types.device=/dev/zero"});
  EXPECT_EQ(r.exit_code, 0) << r;  // the only instance's loop returns: the system ends
  const std::string recorded = read_file(events);
  EXPECT_THAT(recorded, HasSubstr("param count=7\n"));
  EXPECT_THAT(recorded, HasSubstr("param tags=c\n"));
  EXPECT_THAT(recorded, HasSubstr("param device=/dev/zero\n"));
  EXPECT_THAT(recorded, HasSubstr("param mode=fast\n"));  // a default
}

class CliSignalTest : public CliTest, public testing::WithParamInterface<int> {};

TEST_P(CliSignalTest, ABusySystemStopsCleanlyOnASignal) {
  const auto file = system_file(run_ini("busy"),
                                "[test_recorder:a]\nevent_file = @EVENTS@\n"
                                "[test_worker:b]\nevent_file = @EVENTS@\nreplicas = 2\n"
                                "[test_counter:c]\nrate_hz = 1000\nevent_file = @EVENTS@\n");
  Cli cli(dir, {"run", file.string(), "--plugin-path", good});
  ASSERT_TRUE(eventually([&] { return named("run").size() == 4; })) << read_file(events) << cli.err();
  cli.signal(GetParam());
  const auto r = cli.wait();
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(r.err, HasSubstr(GetParam() == SIGINT ? "received SIGINT, stopping" : "received SIGTERM, stopping"));
  EXPECT_THAT(named("construct"), ElementsAre("a", "b#0", "b#1", "c"));
  EXPECT_THAT(named("destruct"), ElementsAre("c", "b#1", "b#0", "a")) << "each exactly once, in reverse order";
}

// A plugin that starts a thread while it is loaded (OpenBLAS does, under OpenCV): before the
// fix that thread did not block SIGTERM, so the signal killed the process (exit by signal, no
// orderly stop, the control segment and the run lock left behind).
TEST_P(CliSignalTest, AThreadAPluginStartsWhileLoadedDoesNotTakeTheSignal) {
  const std::string system = compage_test::unique("pool");
  const auto file =
      system_file(run_ini("pool"), "[system]\nname = " + system + "\n[test_idle_with_pool:idle]\n");
  Cli cli(dir, {"run", file.string(), "--plugin-path", COMPAGE_TEST_THREAD_AT_LOAD_DIR});
  ASSERT_TRUE(eventually([&] { return !icom::shm_segments(system).empty(); })) << cli.err();
  cli.signal(GetParam());
  const auto r = cli.wait();
  EXPECT_EQ(r.signal, 0) << r;
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(r.err,
              HasSubstr(GetParam() == SIGINT ? "received SIGINT, stopping" : "received SIGTERM, stopping"));
  EXPECT_TRUE(icom::shm_segments(system).empty()) << testing::PrintToString(icom::shm_segments(system));
}

INSTANTIATE_TEST_SUITE_P(Signals, CliSignalTest, testing::Values(SIGTERM, SIGINT),
                         [](const testing::TestParamInfo<int>& param_info) {
                           return std::string(param_info.param == SIGINT ? "SIGINT" : "SIGTERM");
                         });

// What a system leaves in icom's segment directory: its segments and its run lock (icom
// names them and lists them).
std::vector<std::string> files_of(const std::string& system) {
  return icom::shm_segments(compage::icom_domain_name(system));
}

TEST_F(CliTest, ASecondSignalExitsAtOnceAndLeavesNothing) {
  // The first SIGTERM starts an orderly stop that waits (up to 20 s) for a busy loop; a
  // second one, a while later, ends the process immediately with 128 + 15.
  const auto file = system_file(run_ini("stuck"),
                                "[system]\nstop_timeout = 20s\n"
                                "[test_stubborn:s]\nbusy_for = 20s\nevent_file = @EVENTS@\n");
  const std::string system = file.stem().string();
  Cli cli(dir, {"run", file.string(), "--plugin-path", good});
  ASSERT_TRUE(eventually([&] { return named("run").size() == 1; })) << cli.err();
  EXPECT_FALSE(files_of(system).empty()) << "its control segment and run lock";
  cli.signal(SIGTERM);
  ASSERT_TRUE(eventually([&] { return cli.err().find("received SIGTERM") != std::string::npos; })) << cli.err();
  std::this_thread::sleep_for(1200ms);  // past the grace for a duplicate (duplicate_signal_grace)
  cli.signal(SIGTERM);
  const auto r = cli.wait();
  EXPECT_EQ(r.exit_code, 128 + SIGTERM) << r;
  EXPECT_THAT(r.err, HasSubstr("second signal, exiting immediately"));
  EXPECT_THAT(files_of(system), testing::IsEmpty()) << "no segment and no lock left";
}

TEST_F(CliTest, TheSameSignalTwiceAtOnceStillStopsInOrder) {
  // timeout(1), systemd and container runtimes signal the process and then its group: the
  // second SIGTERM, from the same sender right after the first, is the same request.
  const auto file = system_file(run_ini("twice"),
                                "[system]\nstop_timeout = 20s\n"
                                "[test_stubborn:s]\nbusy_for = 1500ms\nevent_file = @EVENTS@\n");
  const std::string system = file.stem().string();
  Cli cli(dir, {"run", file.string(), "--plugin-path", good});
  ASSERT_TRUE(eventually([&] { return named("run").size() == 1; })) << cli.err();
  cli.signal(SIGTERM);
  ASSERT_TRUE(eventually([&] { return cli.err().find("received SIGTERM") != std::string::npos; }))
      << cli.err();
  cli.signal(SIGTERM);
  const auto r = cli.wait();
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_THAT(r.err, Not(HasSubstr("exiting immediately")));
  EXPECT_THAT(r.err, HasSubstr("the same stop signal again (a duplicate), still stopping in order"));
  EXPECT_THAT(named("loop-end"), ElementsAre("s")) << "the orderly stop waited for the loop";
  EXPECT_THAT(files_of(system), testing::IsEmpty());
}

TEST_F(CliTest, ASecondRunOfASystemIsRefusedUnlessItJoins) {
  const auto file = system_file(run_ini("once"), "[test_recorder:r]\nevent_file = @EVENTS@\n");
  Cli first(dir, {"run", file.string(), "--plugin-path", good});
  ASSERT_TRUE(eventually([&] { return named("run").size() == 1; })) << first.err();
  const auto second = run({"run", file.string(), "--plugin-path", good});
  EXPECT_EQ(second.exit_code, 2) << second;
  EXPECT_THAT(second.err, HasSubstr(file.string() + ": system '" + file.stem().string() +
                                    "' is already running on this host (launcher pid " +
                                    std::to_string(first.pid()) + ")"));
  EXPECT_THAT(second.err, HasSubstr("--join"));
  // Joining a run that does not join is refused too.
  const auto joining = run({"run", file.string(), "--plugin-path", good, "--join", "--duration", "100ms"});
  EXPECT_EQ(joining.exit_code, 2) << joining;
  EXPECT_EQ(named("run").size(), 1u) << "neither started an instance";
  first.signal(SIGTERM);
  EXPECT_EQ(first.wait().exit_code, 0);
  const auto third = run({"run", file.string(), "--plugin-path", good, "--duration", "100ms"});
  EXPECT_EQ(third.exit_code, 0) << third;
  EXPECT_THAT(files_of(file.stem().string()), testing::IsEmpty());
}

TEST_F(CliTest, ALoopThatIgnoresStopIsNamedAndExitsOne) {
  const auto file = system_file(run_ini("stubborn"),
                                "[system]\nstop_timeout = 200ms\n"
                                "[test_recorder:r]\nevent_file = @EVENTS@\n"
                                "[test_stubborn:s]\nbusy_for = 3s\nevent_file = @EVENTS@\n");
  Cli cli(dir, {"run", file.string(), "--plugin-path", good});
  ASSERT_TRUE(eventually([&] { return named("run").size() == 2; })) << cli.err();
  cli.signal(SIGTERM);
  const auto r = cli.wait();
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, HasSubstr("compage: instance 's' did not stop (its loop ignores the stop request)"));
  EXPECT_THAT(named("destruct"), ElementsAre("r"));
  EXPECT_THAT(named("loop-end"), testing::IsEmpty()) << "the process did not wait for the busy loop";
  EXPECT_THAT(files_of(file.stem().string()), testing::IsEmpty()) << "it left nothing behind either";
}

TEST_F(CliTest, AConstructorFailureExitsTwoAndStartsNothing) {
  const auto file =
      system_file(run_ini("fails"),
                  "[test_recorder:a]\nevent_file = @EVENTS@\n"
                  "[test_throwing_constructor:c]\nevent_file = @EVENTS@\nmessage = camera not found\n");
  const auto r = run({"run", file.string(), "--plugin-path", good});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_THAT(r.err, HasSubstr(file.string() +
                               ":3: instance 'c' (test_throwing_constructor) failed to initialise: camera not found; "
                               "no loop was started"));
  EXPECT_TRUE(named("run").empty());
  EXPECT_THAT(named("destruct"), ElementsAre("a"));
}

TEST_F(CliTest, AnExceptionInALoopExitsOne) {
  const auto file = system_file(run_ini("throws"),
                                "[test_throwing_loop:t]\nafter = 3\n"
                                "[test_recorder:r]\nevent_file = @EVENTS@\n");
  const auto r = run({"run", file.string(), "--plugin-path", good});
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_THAT(r.err, HasSubstr("compage: instance 't' failed: step 3 went wrong"));
  EXPECT_THAT(named("destruct"), ElementsAre("r"));
}

TEST_F(CliTest, RunOfABadOrEmptySystemExitsTwo) {
  const auto bad = system_file(run_ini("bad"), "[test_worker:w]\nrate_hz = 10\n");
  const auto r = run({"run", bad.string(), "--plugin-path", good});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_THAT(r.err, HasSubstr(bad.string() + ":2: [test_worker:w] unknown key 'rate_hz'"));
  const auto empty = system_file(run_ini("empty"), "[test_worker:w]\nenabled = no\n");
  const auto e = run({"run", empty.string(), "--plugin-path", good});
  EXPECT_EQ(e.exit_code, 2) << e;
  EXPECT_THAT(e.err, HasSubstr("no enabled instance to run"));
  const auto unknown = system_file(run_ini("unknown"), "[test_counter:c]\nrate_hz = 1\n");
  const auto u = run({"run", unknown.string()});  // the test plugins are not on the search path
  EXPECT_EQ(u.exit_code, 2) << u;
  EXPECT_THAT(u.err, HasSubstr(unknown.string() + ":1: [test_counter:c] unknown component 'test_counter'"));
}

// `validate` refuses what `run` refuses, with the same message: a file with nothing to run.
TEST_F(CliTest, ValidateRefusesWhatRunRefuses) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "no instance to run"},
      {"  \n\t\n", "no instance to run"},
      {"; only a comment\n[system]\nname = x\n", "no instance to run"},
      {"[test_worker:a]\nenabled = false\n[test_worker:b]\nenabled = off\n",
       "no enabled instance to run: every instance has enabled = false"},
  };
  int n = 0;
  for (const auto& [text, what] : cases) {
    const auto file = system_file("nothing" + std::to_string(++n) + ".ini", text);
    const auto v = run({"validate", file.string(), "--plugin-path", good});
    const auto r = run({"run", file.string(), "--plugin-path", good, "--duration", "1s"});
    EXPECT_EQ(v.exit_code, 2) << v;
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_THAT(v.err, HasSubstr(file.string() + ": " + what)) << v;
    EXPECT_EQ(v.err, r.err);
    EXPECT_THAT(v.out, Not(HasSubstr("ok"))) << v;
  }
}

// Without -P, an unknown component's error says where compage looked and how to add a folder.
TEST_F(CliTest, UnknownComponentListsThePluginPathSearched) {
  const auto file = system_file("unknown.ini", "[test_counter:c]\nrate_hz = 1\n");
  const auto r = run({"validate", file.string()});
  EXPECT_EQ(r.exit_code, 2) << r;
  const auto exe_dir = fs::path(COMPAGE_TEST_CLI).parent_path();
  EXPECT_THAT(r.err, HasSubstr("note: plugin path searched: ")) << r;
  EXPECT_THAT(r.err, HasSubstr((exe_dir / ".." / "lib" / "compage").lexically_normal().string())) << r;
  EXPECT_THAT(r.err, HasSubstr("add the folder of its plugin with -P DIR or COMPAGE_PLUGIN_PATH")) << r;
  const auto with = run({"validate", file.string(), "-P", dir.path().string()});
  EXPECT_THAT(with.err, HasSubstr("note: plugin path searched: " + dir.path().string() + ", ")) << with;
}

// -P naming a folder that does not exist, or a file, is a bad command line, not an empty folder.
TEST_F(CliTest, PluginPathMustBeAnExistingFolder) {
  const auto file = system_file("good.ini", "[test_worker:w]\n");
  const std::string missing = (dir / "no-such-folder").string();
  for (const auto& command : {"validate", "run", "list"}) {
    std::vector<std::string> args = {command};
    if (std::string(command) != "list") args.push_back(file.string());
    args.insert(args.end(), {"-P", good, "-P", missing});
    const auto r = run(args);
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r;
    EXPECT_THAT(r.err, HasSubstr("--plugin-path: Directory does not exist: " + missing)) << r;
  }
  const auto r = run({"validate", file.string(), "-P", COMPAGE_TEST_GOOD_PLUGIN});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_THAT(r.err, HasSubstr(std::string("--plugin-path: Directory is actually a file: ") +
                               COMPAGE_TEST_GOOD_PLUGIN))
      << r;
  EXPECT_EQ(run({"validate", file.string(), "-P", good}).exit_code, 0);
}

}  // namespace
