// Process groups with real processes: `compage run` starts one child per group, supervises it
// (restart policy, backoff, max_restarts), and leaves nothing behind, not even when it is
// killed with kill -9. Also a dds topic between two instances of one system, configured
// through the [dds] section.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>

#include <spdlog/sinks/null_sink.h>

#include "compage/config.hpp"
#include "compage/system.hpp"
#include "icom/shm_names.hpp"
#include "test_support.hpp"

extern char** environ;

namespace {

using compage_test::spawn;
using compage_test::TempDir;
using compage_test::wait_exit;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace std::chrono_literals;
namespace fs = compage_test::fs;

const std::string plugins = fs::path(COMPAGE_TEST_PORTS_PLUGIN).parent_path().string();


// The pid of the child of `launcher` running process group `group`, or -1.
pid_t group_pid(pid_t launcher, const std::string& group) {
  const std::string needle = std::string("--group") + '\0' + group + '\0';
  DIR* dir = opendir("/proc");
  if (dir == nullptr) return -1;
  pid_t found = -1;
  while (const dirent* entry = readdir(dir)) {
    const pid_t pid = static_cast<pid_t>(std::atoi(entry->d_name));
    if (pid <= 0) continue;
    const auto stat = compage_test::read_file(fs::path("/proc") / entry->d_name / "stat");
    const auto paren = stat.rfind(')');
    if (paren == std::string::npos) continue;
    std::istringstream fields(stat.substr(paren + 2));
    char state = 0;
    pid_t ppid = 0;
    fields >> state >> ppid;
    if (ppid != launcher || state == 'Z') continue;
    if (compage_test::read_file(fs::path("/proc") / entry->d_name / "cmdline").find(needle) != std::string::npos) {
      found = pid;
    }
  }
  closedir(dir);
  return found;
}

std::size_t count_of(const fs::path& file, const std::string& word) {
  return compage_test::events_named(file, word).size();
}

// The system's files in icom's segment directory: its segments and its run lock.
std::vector<std::string> segments_of(const std::string& system) {
  return icom::shm_segments(compage::icom_domain_name(system));
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

using compage_test::unique;

// prod publishes numbers, cons (another process) records them; both restart on failure.
std::string two_groups(const std::string& system, const fs::path& events) {
  return "[system]\nname = " + system + "\nstop_timeout = 2s\n"
         "[number_source:src]\nout.out = numbers\nprocess = prod\n"
         "[number_sink:sink]\nin.in = numbers\nprocess = cons\nevent_file = " + compage_test::quoted(events) + "\n"
         "[process:prod]\nrestart = on-failure\nrestart_backoff = 50ms\n"
         "[process:cons]\nrestart = on-failure\nrestart_backoff = 50ms\n";
}

TEST(Supervision, KilledGroupRestartsAndResumesWhileTheOtherKeepsRunning) {
  TempDir dir;
  const std::string system = unique("place-kill");
  const auto events = dir / "events";
  const auto ini = dir.write("two.ini", two_groups(system, events));
  const auto log = dir / "run.log";
  const pid_t launcher = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  ASSERT_GT(launcher, 0);
  ASSERT_TRUE(compage_test::eventually([&] { return count_of(events, "got") > 50; }))
      << compage_test::read_file(log);
  for (const std::string victim : {"cons", "prod", "cons"}) {  // a bounded loop of kill -9
    const std::string survivor = victim == "cons" ? "prod" : "cons";
    const pid_t killed = group_pid(launcher, victim);
    const pid_t other = group_pid(launcher, survivor);
    ASSERT_GT(killed, 0) << compage_test::read_file(log);
    ASSERT_GT(other, 0);
    ASSERT_EQ(kill(killed, SIGKILL), 0);
    pid_t restarted = -1;
    ASSERT_TRUE(compage_test::eventually([&] {
      restarted = group_pid(launcher, victim);
      return restarted > 0 && restarted != killed;
    })) << compage_test::read_file(log);
    const auto before = count_of(events, "got");
    EXPECT_TRUE(compage_test::eventually([&] { return count_of(events, "got") > before + 50; }))
        << "the flow resumes after " << victim << " restarted\n" << compage_test::read_file(log);
    EXPECT_EQ(group_pid(launcher, survivor), other) << survivor << " kept running";
  }
  ASSERT_EQ(kill(launcher, SIGTERM), 0);
  EXPECT_EQ(wait_exit(launcher, 30s), 0) << compage_test::read_file(log);
  const auto text = compage_test::read_file(log);
  EXPECT_EQ(occurrences(text, "was killed by signal 9 (SIGKILL); restarting it in"), 3u) << text;
  EXPECT_THAT(text, HasSubstr("process group 'cons': stopped, 2 restarts"));
  EXPECT_THAT(text, HasSubstr("[cons/" + system + "]"));  // child lines carry the group
  EXPECT_TRUE(compage_test::eventually([&] { return segments_of(system).empty(); }, 5s));
}

TEST(Supervision, LauncherKilledLeavesNoProcessAndNoSegment) {
  // Orphans are reparented to this process, so "no process left" is "no child left here".
  ASSERT_EQ(prctl(PR_SET_CHILD_SUBREAPER, 1), 0);
  TempDir dir;
  const std::string system = unique("place-orphan");
  const auto events = dir / "events";
  const auto ini = dir.write("two.ini", two_groups(system, events));
  const auto log = dir / "run.log";
  const pid_t launcher = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  ASSERT_GT(launcher, 0);
  ASSERT_TRUE(compage_test::eventually([&] { return count_of(events, "got") > 20; })) << compage_test::read_file(log);
  const pid_t prod = group_pid(launcher, "prod");
  const pid_t cons = group_pid(launcher, "cons");
  ASSERT_GT(prod, 0);
  ASSERT_GT(cons, 0);
  EXPECT_FALSE(segments_of(system).empty());
  ASSERT_EQ(kill(launcher, SIGKILL), 0);
  EXPECT_EQ(wait_exit(launcher, 10s), 128 + SIGKILL);
  // Reap whatever comes our way until nothing is left (bounded).
  const bool all_gone = compage_test::eventually(
      [] {
        while (waitpid(-1, nullptr, WNOHANG) > 0) {
        }
        return waitpid(-1, nullptr, WNOHANG) < 0 && errno == ECHILD;
      },
      15s);
  EXPECT_TRUE(all_gone) << "a process outlived the launcher";
  EXPECT_FALSE(fs::exists("/proc/" + std::to_string(prod)));
  EXPECT_FALSE(fs::exists("/proc/" + std::to_string(cons)));
  EXPECT_TRUE(compage_test::eventually([&] { return segments_of(system).empty(); }, 10s))
      << "left in " << icom::shm_directory() << ": " << testing::PrintToString(segments_of(system));
}

TEST(Supervision, CrashesAreIsolatedAndMaxRestartsKeepsAGroupDown) {
  TempDir dir;
  const std::string system = unique("place-crash");
  const auto events = dir / "events";
  const auto ini = dir.write(
      "crash.ini", "[system]\nname = " + system + "\nstop_timeout = 2s\n"
                   "[number_source:src]\nout.out = numbers\n"  // the main process
                   "[number_sink:sink]\nin.in = numbers\nprocess = sink\nevent_file = " + compage_test::quoted(events) + "\n"
                   "[crasher:aborts]\nhow = abort\nafter = 50ms\nprocess = a\nrestart = on-failure\n"
                   "restart_backoff = 20ms\nmax_restarts = 2\n"
                   "[crasher:segfaults]\nhow = segv\nafter = 50ms\nprocess = s\n"
                   "[crasher:throws]\nhow = throw\nafter = 50ms\nprocess = t\n"
                   "[crasher:exits]\nhow = exit\nafter = 50ms\nprocess = e\nrestart = always\nmax_restarts = 1\n"
                   "restart_backoff = 0s\n");
  const auto log = dir / "run.log";
  const pid_t launcher = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  ASSERT_GT(launcher, 0);
  ASSERT_TRUE(compage_test::eventually([&] {
    const auto text = compage_test::read_file(log);
    return text.find("process group 'a'") != std::string::npos &&
           text.find("max_restarts = 2 reached: it stays down") != std::string::npos &&
           text.find("max_restarts = 1 reached") != std::string::npos &&
           text.find("process group 's' (pid") != std::string::npos &&
           text.find("process group 't' (pid") != std::string::npos;
  })) << compage_test::read_file(log);
  const auto before = count_of(events, "got");
  EXPECT_TRUE(compage_test::eventually([&] { return count_of(events, "got") > before + 50; }))
      << "the survivors keep their flow";
  ASSERT_EQ(kill(launcher, SIGTERM), 0);
  EXPECT_EQ(wait_exit(launcher, 30s), 1) << "failed groups make the run a failure\n" << compage_test::read_file(log);
  const auto text = compage_test::read_file(log);
  EXPECT_EQ(occurrences(text, "process group 'a' (pid"), 3u) << "started once, restarted twice\n" << text;
  EXPECT_THAT(text, HasSubstr("process group 'a': failed, 2 restarts"));
  EXPECT_THAT(text, HasSubstr("restart = never: it stays down"));
  EXPECT_THAT(text, HasSubstr("exited with code 1; restart = never"));  // the uncaught exception
  EXPECT_THAT(text, HasSubstr("exited with code 3"));
  EXPECT_THAT(text, HasSubstr("process group 'sink': stopped, 0 restarts"));
  EXPECT_TRUE(compage_test::eventually([&] { return segments_of(system).empty(); }, 5s));
}

// The number in "... (pid N) ..." after `what` in the log, or -1.
pid_t pid_after(const std::string& text, const std::string& what) {
  const auto at = text.find(what);
  return at == std::string::npos ? -1 : static_cast<pid_t>(std::atoi(text.c_str() + at + what.size()));
}

TEST(Supervision, AKilledJanitorIsReplacedAndTheNextOneStillCleansUp) {
  ASSERT_EQ(prctl(PR_SET_CHILD_SUBREAPER, 1), 0);
  TempDir dir;
  const std::string system = unique("place-janitor");
  const auto events = dir / "events";
  const auto ini = dir.write("two.ini", two_groups(system, events));
  const auto log = dir / "run.log";
  const pid_t launcher = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  ASSERT_GT(launcher, 0);
  ASSERT_TRUE(compage_test::eventually([&] { return count_of(events, "got") > 20; }))
      << compage_test::read_file(log);
  const pid_t janitor = pid_after(compage_test::read_file(log), "the janitor (pid ");
  ASSERT_GT(janitor, 0) << compage_test::read_file(log);
  ASSERT_EQ(kill(janitor, SIGKILL), 0);
  const std::string reaped = "the janitor (pid " + std::to_string(janitor) +
                             ") was killed by signal 9 (SIGKILL); started another (pid ";
  ASSERT_TRUE(compage_test::eventually([&] {
    return compage_test::read_file(log).find(reaped) != std::string::npos;
  })) << compage_test::read_file(log);
  const auto text = compage_test::read_file(log);
  EXPECT_THAT(text, testing::ContainsRegex("\\[warning\\] the janitor \\(pid " + std::to_string(janitor)));
  const pid_t next = pid_after(text, reaped);
  EXPECT_GT(next, 0);
  EXPECT_NE(next, janitor);
  EXPECT_TRUE(compage_test::eventually([&] { return !fs::exists("/proc/" + std::to_string(janitor)); }))
      << "the dead janitor is reaped, not left a zombie";
  EXPECT_TRUE(fs::exists("/proc/" + std::to_string(next)));
  ASSERT_EQ(kill(launcher, SIGKILL), 0);
  EXPECT_EQ(wait_exit(launcher, 10s), 128 + SIGKILL);
  EXPECT_TRUE(compage_test::eventually([&] { return segments_of(system).empty(); }, 15s))
      << "left in " << icom::shm_directory() << ": " << testing::PrintToString(segments_of(system));
  compage_test::eventually(
      [] {
        while (waitpid(-1, nullptr, WNOHANG) > 0) {
        }
        return waitpid(-1, nullptr, WNOHANG) < 0 && errno == ECHILD;
      },
      15s);
}

TEST(Supervision, ACrashNamesTheGroupsInstancesAndTheOneThatCrashed) {
  TempDir dir;
  const std::string system = unique("place-segv");
  const auto ini = dir.write("robot.ini", "[system]\nname = " + system +
                                              "\nstop_timeout = 2s\n"
                                              "[number_source:a]\nout.out = numbers\nprocess = robot\n"
                                              "[crasher:b]\nhow = segv\nafter = 100ms\nprocess = robot\n");
  const auto log = dir / "run.log";
  const pid_t launcher = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  ASSERT_GT(launcher, 0);
  EXPECT_EQ(wait_exit(launcher, 30s), 1) << "every group ended, one of them failed\n"
                                         << compage_test::read_file(log);
  const auto text = compage_test::read_file(log);
  EXPECT_THAT(text,
              testing::ContainsRegex("process group 'robot' \\(pid [0-9]+, instances a, b\\) was killed by "
                                     "signal 11 \\(SIGSEGV\\)(, core dumped)?; instance 'b' was in its loop; "
                                     "restart = never: it stays down"))
      << text;
  EXPECT_TRUE(compage_test::eventually([&] { return segments_of(system).empty(); }, 5s));
}

// restart = on-failure leaves a group that exited with 0 down; the backoff doubles from
// restart_backoff with each restart in a row, up to max_restarts.
TEST(Supervision, OnFailureLeavesACleanExitDownAndTheBackoffDoubles) {
  TempDir dir;
  const std::string system = unique("place-backoff");
  const auto events = dir / "events";
  const auto ini = dir.write(
      "backoff.ini", "[system]\nname = " + system +
                         "\nstop_timeout = 2s\n"
                         "[number_source:src]\nout.out = numbers\n"  // the main process keeps the run going
                         "[crasher:done]\nhow = return\nafter = 20ms\nprocess = clean\nrestart = on-failure\n"
                         "restart_backoff = 10ms\n"
                         "[crasher:exits]\nhow = exit\nafter = 20ms\nprocess = e\nrestart = always\n"
                         "restart_backoff = 40ms\nmax_restarts = 3\n");
  const auto log = dir / "run.log";
  const pid_t launcher = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  ASSERT_GT(launcher, 0);
  ASSERT_TRUE(compage_test::eventually([&] {
    const auto text = compage_test::read_file(log);
    return text.find("max_restarts = 3 reached") != std::string::npos &&
           text.find("process group 'clean' (pid") != std::string::npos &&
           text.find("it stays down", text.find("process group 'clean' (pid")) != std::string::npos;
  })) << compage_test::read_file(log);
  ASSERT_EQ(kill(launcher, SIGTERM), 0);
  EXPECT_EQ(wait_exit(launcher, 30s), 1) << compage_test::read_file(log);
  const auto text = compage_test::read_file(log);
  EXPECT_THAT(text, testing::ContainsRegex(
                        "process group 'clean' \\(pid [0-9]+, instance done\\) exited with code 0; "
                        "restart = on-failure: it stays down"));
  EXPECT_EQ(occurrences(text, "process group 'clean' (pid"), 1u) << "started once, never restarted\n" << text;
  EXPECT_THAT(text, HasSubstr("process group 'clean': stopped, 0 restarts"));
  EXPECT_THAT(text, HasSubstr("exited with code 3; restarting it in 40 ms (restart 1 of 3)"));
  EXPECT_THAT(text, HasSubstr("exited with code 3; restarting it in 80 ms (restart 2 of 3)"));
  EXPECT_THAT(text, HasSubstr("exited with code 3; restarting it in 160 ms (restart 3 of 3)"));
  EXPECT_THAT(text, HasSubstr("exited with code 3; max_restarts = 3 reached: it stays down"));
  EXPECT_TRUE(compage_test::eventually([&] { return segments_of(system).empty(); }, 5s));
}

TEST(Supervision, InprocAcrossProcessesIsRefusedBeforeAnythingStarts) {
  TempDir dir;
  const auto ini = dir.write("bad.ini", "[system]\nname = " + unique("place-bad") +
                                            "\n[number_source:src]\nout.out = numbers\nprocess = a\n"
                                            "[number_sink:sink]\nin.in = numbers\n[topic:numbers]\ntransport = inproc\n");
  const auto log = dir / "run.log";
  const pid_t pid = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  EXPECT_EQ(wait_exit(pid, 30s), 2);
  EXPECT_THAT(compage_test::read_file(log), HasSubstr("cannot connect instance 'src'"));
}

TEST(DdsTopic, FlowsBetweenTwoInstancesOfOneSystem) {
  const std::string topic = unique("place/dds");
  TempDir dir;
  const auto events = dir / "events";
  auto& registry = compage::ComponentRegistry::global();
  registry.load(COMPAGE_TEST_PORTS_PLUGIN);
  const auto config = compage::parse_system_config(
      "[system]\nname = " + unique("place-dds") +
          "\n[dds]\ndomain_id = " + std::to_string(compage_test::dds_domain_id()) +
          "\nmatch_grace = 20ms\n[number_source:src]\nout.out = " + topic + "\n[number_sink:sink]\nin.in = " +
          topic + "\nevent_file = " + compage_test::quoted(events) + "\n[topic:" + topic +
          "]\ntransport = dds\n"
          "reliability = reliable\n",
      "dds.ini", registry);
  ASSERT_EQ(config.topic(topic)->options.transport, icom::Transport::dds);
  compage::System system(config, std::make_shared<spdlog::sinks::null_sink_mt>());
  system.start();
  EXPECT_TRUE(compage_test::eventually([&] { return count_of(events, "got") > 20; }))
      << "samples crossed Cyclone DDS";
  EXPECT_TRUE(system.stop().clean());
}

}  // namespace

// Context::request_system_stop() in a process group stops the whole system, not only that
// group: the launcher hears it from the group and stops the others (here its own instance,
// which would otherwise run for ever), and the group is not restarted.
TEST(Supervision, ASystemStopAskedInAGroupStopsTheWholeSystem) {
  TempDir dir;
  const std::string system = unique("place-sysstop");
  const auto events = dir / "events";
  const auto ini = dir.write(
      "sysstop.ini", "[system]\nname = " + system +
                         "\nstop_timeout = 2s\n"
                         "[test_counter:quitter]\nrate_hz = 50\nsystem_stop_after = 10\nprocess = worker\n"
                         "event_file = " +
                         compage_test::quoted(events) +
                         "\n"
                         "[process:worker]\nrestart = always\nrestart_backoff = 50ms\n"
                         "[test_counter:forever]\nrate_hz = 50\nevent_file = " +
                         compage_test::quoted(events) + "\n");
  const auto log = dir / "run.log";
  const pid_t launcher =
      spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", COMPAGE_TEST_GOOD_DIR, "-d", "60s"}, log);
  ASSERT_GT(launcher, 0);
  EXPECT_EQ(wait_exit(launcher, 30s), 0) << compage_test::read_file(log);
  const auto text = compage_test::read_file(log);
  EXPECT_THAT(text, HasSubstr("stopping (instance 'quitter' of process group 'worker'"));
  EXPECT_THAT(text, HasSubstr("asked the system to stop)"));
  EXPECT_THAT(text, Not(HasSubstr("restarting it in"))) << "an asked-for stop is not a restart";
  EXPECT_EQ(count_of(events, "steps"), 2u) << "both instances ran and were destroyed";
  EXPECT_TRUE(compage_test::eventually([&] { return segments_of(system).empty(); }, 5s));
}
