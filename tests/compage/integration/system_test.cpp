// compage::System in-process with the real test plugins: threads per instance, lifecycle,
// failures in constructors and loops, stop requests that are ignored, destruction order,
// statistics, and the ways a system ends.
//
// Timing: nothing here asserts a tight time. Bounds are either guaranteed by the code (a
// duration is never cut short) or loose by an order of magnitude.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "compage/config.hpp"
#include "compage/error.hpp"
#include "compage/system.hpp"
#include "test_support.hpp"

namespace {

using compage::InstanceState;
using compage_test::error_message;
using compage_test::event_field;
using compage_test::events_named;
using compage_test::eventually;
using compage_test::TempDir;
using testing::ElementsAre;
using testing::HasSubstr;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

class SystemTest : public testing::Test {
 protected:
  compage::ComponentRegistry& registry = compage_test::registry_with_test_plugins();
  TempDir dir;
  const std::filesystem::path events = dir / "events.txt";
  std::ostringstream log_text;
  spdlog::sink_ptr sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log_text);

  /// A validated config from .ini text; @EVENTS@ stands for this test's event file.
  compage::SystemConfig config(std::string text) {
    const std::string placeholder = "@EVENTS@";
    for (auto at = text.find(placeholder); at != std::string::npos; at = text.find(placeholder)) {
      text.replace(at, placeholder.size(), compage_test::quoted(events));
    }
    return compage::parse_system_config(text, "sys.ini", registry);
  }
  std::vector<std::string> named(const std::string& event) const { return events_named(events, event); }
  bool has_event(const std::string& event, const std::string& instance) const {
    const auto names = named(event);
    return std::find(names.begin(), names.end(), instance) != names.end();
  }
  static InstanceState state_of(const compage::System& system, const std::string& instance) {
    return system.status(instance).state;
  }
  std::string logged() {
    sink->flush();
    return log_text.str();
  }
};

TEST_F(SystemTest, ReplicasRunEachInAThreadOfItsOwn) {
  compage::System system(config(
      "[test_recorder:x]\nreplicas = 3\nevent_file = @EVENTS@\n"
      "[test_worker:w]\nevent_file = @EVENTS@\n"),
                         sink);
  system.start();
  ASSERT_TRUE(eventually([&] { return named("run").size() == 4; })) << compage_test::read_file(events);

  const std::vector<std::string> names = {"x#0", "x#1", "x#2", "w"};
  std::set<std::string> threads;
  for (const auto& name : names) {
    const std::string tid = event_field(events, "construct", name, "tid");
    EXPECT_FALSE(tid.empty()) << name;
    EXPECT_EQ(event_field(events, "run", name, "tid"), tid) << name << ": constructed and run in one thread";
    EXPECT_NE(tid, std::to_string(::gettid())) << name << ": not in the caller's thread";
    EXPECT_EQ(event_field(events, "construct", name, "thread"), name) << "the thread is named after the instance";
    threads.insert(tid);
  }
  EXPECT_EQ(threads.size(), names.size()) << "every instance has a thread of its own";
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(event_field(events, "construct", "x#" + std::to_string(i), "replica"), std::to_string(i) + "/3");
  }
  EXPECT_EQ(event_field(events, "construct", "w", "replica"), "0/1");

  const auto status = system.status();
  ASSERT_EQ(status.size(), 4u);
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(status[i].name, names[i]);
    EXPECT_EQ(status[i].state, InstanceState::running) << names[i];
  }
  EXPECT_EQ(status[0].component, "test_recorder");
  EXPECT_EQ(status[3].component, "test_worker");

  const auto report = system.stop();
  EXPECT_TRUE(report.clean());
  EXPECT_THAT(named("destruct"), ElementsAre("w", "x#2", "x#1", "x#0"));
  for (const auto& name : names) {
    EXPECT_EQ(event_field(events, "destruct", name, "tid"), event_field(events, "construct", name, "tid"))
        << name << ": destroyed in its own thread";
  }
}

TEST_F(SystemTest, LifecycleStatesThroughStatus) {
  compage::System system(config(
      "[test_counter:c]\nrate_hz = 200\nstop_after = 3\nevent_file = @EVENTS@\n"
      "[test_recorder:r]\nevent_file = @EVENTS@\n"),
                         sink);
  EXPECT_EQ(state_of(system, "c"), InstanceState::created);
  EXPECT_EQ(state_of(system, "r"), InstanceState::created);
  EXPECT_TRUE(named("construct").empty()) << "nothing is constructed before start()";

  system.start();
  EXPECT_THAT(named("construct"), ElementsAre("c", "r"));
  EXPECT_EQ(state_of(system, "r"), InstanceState::running);
  // c ends its own loop after 3 steps: stopping (loop over), not yet destroyed.
  ASSERT_TRUE(eventually([&] { return state_of(system, "c") == InstanceState::stopping; }));
  EXPECT_EQ(system.status("c").statistics.iterations, 3u);
  EXPECT_FALSE(has_event("destruct", "c"));
  EXPECT_EQ(state_of(system, "r"), InstanceState::running);
  EXPECT_FALSE(system.wait_for(50ms)) << "r still runs, so the system does";

  EXPECT_THAT(error_message([&] { system.start(); }), HasSubstr("already started"));
  EXPECT_THAT(error_message([&] { (void)system.status("nope"); }), HasSubstr("has no instance 'nope'"));

  EXPECT_TRUE(system.stop().clean());
  EXPECT_EQ(state_of(system, "c"), InstanceState::stopped);
  EXPECT_EQ(state_of(system, "r"), InstanceState::stopped);
  EXPECT_TRUE(system.stop().clean()) << "stop() is idempotent";
  EXPECT_EQ(named("destruct").size(), 2u);
  EXPECT_STREQ(compage::to_string(InstanceState::stopping), "stopping");
}

TEST_F(SystemTest, AFailingConstructorStartsNoLoopAndUnwindsInReverse) {
  compage::System system(config(
      "[test_recorder:a]\nevent_file = @EVENTS@\n"  // line 1
      "[test_recorder:b]\nevent_file = @EVENTS@\n"  // line 3
      "[test_throwing_constructor:c]\nevent_file = @EVENTS@\nmessage = no hardware\n"  // line 5
      "[test_recorder:d]\nevent_file = @EVENTS@\n"),
                         sink);
  EXPECT_EQ(error_message([&] { system.start(); }),
            "sys.ini:5: instance 'c' (test_throwing_constructor) failed to initialise: no hardware; no loop was "
            "started");
  EXPECT_THAT(named("construct"), ElementsAre("a", "b"));
  EXPECT_THAT(named("construct-attempt"), ElementsAre("c"));
  EXPECT_TRUE(named("run").empty()) << compage_test::read_file(events);
  EXPECT_THAT(named("destruct"), ElementsAre("b", "a"));
  EXPECT_EQ(state_of(system, "a"), InstanceState::stopped);
  EXPECT_EQ(state_of(system, "b"), InstanceState::stopped);
  EXPECT_EQ(state_of(system, "c"), InstanceState::failed);
  EXPECT_EQ(system.status("c").error, "no hardware");
  EXPECT_EQ(state_of(system, "d"), InstanceState::created);
  EXPECT_TRUE(system.wait_for(1s));
  (void)system.stop();
  EXPECT_THAT(named("destruct"), ElementsAre("b", "a")) << "nothing is destroyed twice";
  EXPECT_THAT(logged(), HasSubstr("failed to initialise: no hardware"));
}

TEST_F(SystemTest, ExceptionInALoopWithOnFailureStopStopsTheSystem) {
  compage::System system(config(
      "[test_throwing_loop:t]\nafter = 3\nevent_file = @EVENTS@\n"
      "[test_recorder:r]\nevent_file = @EVENTS@\n"),
                         sink);
  system.start();
  ASSERT_TRUE(system.wait_for(20s));
  EXPECT_EQ(state_of(system, "t"), InstanceState::failed);
  EXPECT_EQ(system.status("t").error, "step 3 went wrong");
  EXPECT_EQ(system.status("t").statistics.iterations, 2u) << "the failed iteration is not recorded";
  ASSERT_TRUE(eventually([&] { return state_of(system, "r") == InstanceState::stopping; }))
      << "the others are asked to stop";
  const auto report = system.stop();
  EXPECT_THAT(report.failed, ElementsAre("t"));
  EXPECT_TRUE(report.not_stopped.empty());
  EXPECT_FALSE(report.clean());
  EXPECT_EQ(state_of(system, "t"), InstanceState::failed);
  EXPECT_EQ(state_of(system, "r"), InstanceState::stopped);
  EXPECT_THAT(named("destruct"), ElementsAre("r", "t")) << "a failed instance is still destroyed";
  const std::string log = logged();
  EXPECT_THAT(log, HasSubstr("[t]"));
  EXPECT_THAT(log, HasSubstr("failed in its loop: step 3 went wrong; stopping the system (on_failure = stop)"));
}

TEST_F(SystemTest, ExceptionInALoopWithOnFailureContinueKeepsTheOthersRunning) {
  for (const char* policy_at : {"instance", "system"}) {
    SCOPED_TRACE(policy_at);
    const std::string system_section = std::string(policy_at) == "system" ? "[system]\non_failure = continue\n" : "";
    const std::string instance_key = std::string(policy_at) == "instance" ? "on_failure = continue\n" : "";
    compage::System system(config(system_section + "[test_throwing_loop:t]\nafter = 2\n" + instance_key +
                                  "[test_worker:w]\n"),
                           sink);
    system.start();
    ASSERT_TRUE(eventually([&] { return state_of(system, "t") == InstanceState::failed; }));
    const auto before = system.status("w").statistics.iterations;
    ASSERT_TRUE(eventually([&] { return system.status("w").statistics.iterations > before + 5; }))
        << "w keeps working after t failed";
    EXPECT_EQ(state_of(system, "w"), InstanceState::running);
    EXPECT_FALSE(system.wait_for(20ms)) << "the system does not stop";
    const auto report = system.stop();
    EXPECT_THAT(report.failed, ElementsAre("t"));
    EXPECT_EQ(state_of(system, "w"), InstanceState::stopped);
    EXPECT_THAT(logged(), HasSubstr("failed in its loop: step 2 went wrong; the others continue"));
  }
}

TEST_F(SystemTest, ALoopThatIgnoresStopIsReportedByNameWithinTheStopTimeout) {
  {
    compage::System system(config(
        "[system]\nstop_timeout = 200ms\n"
        "[test_recorder:r]\nevent_file = @EVENTS@\n"
        "[test_stubborn:s]\nbusy_for = 2s\nevent_file = @EVENTS@\n"),
                           sink);
    system.start();
    ASSERT_TRUE(eventually([&] { return has_event("run", "s") && has_event("run", "r"); }));
    const auto report = system.stop();
    // stop() returned while the busy loop still spins: it did not wait for it.
    EXPECT_FALSE(has_event("loop-end", "s")) << "stop() waited for the busy loop";
    EXPECT_THAT(report.not_stopped, ElementsAre("s"));
    EXPECT_TRUE(report.failed.empty());
    EXPECT_FALSE(report.clean());
    EXPECT_THAT(named("destruct"), ElementsAre("r")) << "the others are destroyed; s cannot be";
    EXPECT_THAT(logged(), HasSubstr("did not stop within 200 ms: its loop ignores the stop request"));
  }  // ~System leaves s's thread and state alive rather than pull memory from under it
  // Let the busy loop end before the test does, so the process exits cleanly.
  EXPECT_TRUE(eventually([&] { return has_event("loop-end", "s"); }));
  EXPECT_FALSE(has_event("destruct", "s"));
}

TEST_F(SystemTest, DestructorsRunExactlyOnceInReverseStartOrder) {
  compage::System system(config(
      "[test_recorder:a]\nevent_file = @EVENTS@\n"
      "[test_counter:b]\nrate_hz = 100\nevent_file = @EVENTS@\n"
      "[test_worker:c]\nevent_file = @EVENTS@\n"
      "[test_recorder:d]\nevent_file = @EVENTS@\n"),
                         sink);
  system.start();
  ASSERT_TRUE(eventually([&] { return named("run").size() == 4; }));
  EXPECT_TRUE(system.stop().clean());
  (void)system.stop();
  EXPECT_THAT(named("construct"), ElementsAre("a", "b", "c", "d"));
  EXPECT_THAT(named("destruct"), ElementsAre("d", "c", "b", "a"));
}

TEST_F(SystemTest, TheDestructorOfASystemStopsIt) {
  {
    compage::System system(config("[test_recorder:a]\nevent_file = @EVENTS@\n[test_worker:b]\nevent_file = @EVENTS@\n"),
                           sink);
    system.start();
    ASSERT_TRUE(eventually([&] { return named("run").size() == 2; }));
  }
  EXPECT_THAT(named("destruct"), ElementsAre("b", "a"));
  EXPECT_THAT(named("loop-end"), ElementsAre("b"));
}

TEST_F(SystemTest, AnUnstartedSystemConstructsNothing) {
  {
    compage::System system(config("[test_recorder:a]\nevent_file = @EVENTS@\n"), sink);
    EXPECT_TRUE(system.wait_for(1ms));
    EXPECT_TRUE(system.stop().clean());
  }
  EXPECT_FALSE(std::filesystem::exists(events));
}

TEST_F(SystemTest, StatisticsOfAPeriodicComponent) {
  compage::System system(config("[test_counter:c]\nrate_hz = 100\n[test_worker:w]\n"), sink);
  const auto t0 = Clock::now();
  system.start();
  std::this_thread::sleep_for(500ms);
  EXPECT_TRUE(system.stop().clean());
  const double elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();

  const auto s = system.status("c").statistics;
  EXPECT_EQ(s.nominal_period, 10ms);
  // Absolute deadlines: never more iterations than the time allows; under load, fewer.
  EXPECT_LE(s.iterations, static_cast<std::uint64_t>(elapsed_s * 100) + 2);
  EXPECT_GE(s.iterations, 10u);
  EXPECT_EQ(s.period.count, s.iterations - 1);
  EXPECT_EQ(s.execution.count, s.iterations);
  EXPECT_EQ(s.lateness.count, s.iterations);
  EXPECT_GT(s.period.mean_ns, 0.0);
  EXPECT_LE(s.period.mean_ns * static_cast<double>(s.period.count),
            elapsed_s * 1e9);  // the periods fit in the run
  EXPECT_LE(s.period.p50_ns, s.period.p99_ns);
  EXPECT_LE(s.period.p99_ns, s.period.max_ns);
  EXPECT_LT(s.execution.mean_ns, s.period.mean_ns);

  const auto w = system.status("w").statistics;  // free-running, measured with measure_iteration()
  EXPECT_GT(w.iterations, 10u);
  EXPECT_EQ(w.nominal_period.count(), 0);
  EXPECT_EQ(w.lateness.count, 0u);
  EXPECT_GE(w.execution.mean_ns, 0.9e6) << "each iteration sleeps 1 ms";
  EXPECT_THAT(logged(), HasSubstr("c: " + std::to_string(s.iterations) + " iterations"));
}

TEST_F(SystemTest, AComponentCanStopTheWholeSystem) {
  compage::System system(config(
      "[test_counter:c]\nrate_hz = 100\nsystem_stop_after = 3\nevent_file = @EVENTS@\n"
      "[test_recorder:r]\nevent_file = @EVENTS@\n"),
                         sink);
  system.start();
  ASSERT_TRUE(system.wait_for(20s));
  ASSERT_TRUE(eventually([&] { return state_of(system, "r") == InstanceState::stopping; }));
  // c's loop records its last iteration after step() returns: wait for the loop to end.
  ASSERT_TRUE(eventually([&] { return state_of(system, "c") == InstanceState::stopping; }));
  EXPECT_EQ(system.status("c").statistics.iterations, 3u);
  EXPECT_TRUE(system.stop().clean());
  EXPECT_THAT(named("destruct"), ElementsAre("r", "c"));
  EXPECT_EQ(event_field(events, "steps", "c", "count"), "3");
}

TEST_F(SystemTest, TheSystemEndsWhenEveryInstanceIsDone) {
  compage::System system(config(
      "[test_counter:c]\nrate_hz = 200\nstop_after = 2\nreplicas = 2\n"
      "[test_worker:w]\niterations = 5\nevent_file = @EVENTS@\n"),
                         sink);
  system.start();
  ASSERT_TRUE(system.wait_for(20s));
  for (const char* name : {"c#0", "c#1", "w"}) EXPECT_EQ(state_of(system, name), InstanceState::stopping) << name;
  EXPECT_EQ(system.status("w").statistics.iterations, 5u);
  EXPECT_TRUE(system.stop().clean());
  EXPECT_EQ(compage_test::read_lines(events).size(), 4u);  // construct, run, loop-end, destruct
  EXPECT_THAT(compage_test::read_file(events), HasSubstr("loop-end w finished"));
}

TEST_F(SystemTest, RequestStopFromOutsideEndsTheLoops) {
  compage::System system(config("[test_worker:w]\nevent_file = @EVENTS@\n[test_recorder:r]\nevent_file = @EVENTS@\n"),
                         sink);
  system.start();
  std::thread stopper([&] { system.request_stop(); });
  ASSERT_TRUE(system.wait_for(20s));
  stopper.join();
  EXPECT_TRUE(system.stop().clean());
  EXPECT_THAT(compage_test::read_file(events), HasSubstr("loop-end w stop-requested"));
}

TEST_F(SystemTest, ADurationEndsTheSystemAndIsNeverCutShort) {
  compage::System system(config("[system]\nduration = 300ms\n[test_recorder:r]\nevent_file = @EVENTS@\n"), sink);
  const auto t0 = Clock::now();
  system.start();
  system.wait();
  const auto elapsed = Clock::now() - t0;
  EXPECT_GE(elapsed, 300ms);
  EXPECT_LT(elapsed, 30s);
  EXPECT_EQ(state_of(system, "r"), InstanceState::running) << "wait() returns; stop() stops";
  EXPECT_TRUE(system.stop().clean());
  EXPECT_EQ(state_of(system, "r"), InstanceState::stopped);
}

TEST_F(SystemTest, ConfigIsKept) {
  compage::System system(config("[system]\nname = kept\n[test_worker:w]\n"), sink);
  EXPECT_EQ(system.config().name, "kept");
  ASSERT_EQ(system.config().instances.size(), 1u);
}

}  // namespace
