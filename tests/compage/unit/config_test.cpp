// Configuration: parsing and validating .ini files against the test plugins' schemas, every
// class of bad configuration with its file:line message, overrides, replicas and defaults.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "compage/config.hpp"
#include "compage/error.hpp"
#include "test_support.hpp"

namespace {

using compage::Duration;
using compage_test::error_message;
using compage_test::TempDir;
using testing::HasSubstr;
using testing::Not;
using namespace std::chrono_literals;

/// Joins lines with '\n', so element i is line i + 1 of the file.
std::string lines(std::initializer_list<std::string> items) {
  std::string out;
  for (const auto& line : items) out += line + "\n";
  return out;
}

class Config : public testing::Test {
 protected:
  compage::ComponentRegistry& registry = compage_test::registry_with_test_plugins();
  TempDir dir;

  compage::SystemConfig parse(const std::string& text, std::vector<std::string> overrides = {}) {
    return compage::parse_system_config(text, "sys.ini", registry, {.overrides = std::move(overrides), .host = {}});
  }
  std::string error_of(const std::string& text, std::vector<std::string> overrides = {}) {
    return error_message([&] { (void)parse(text, std::move(overrides)); });
  }
  const compage::InstanceConfig& only_instance(const compage::SystemConfig& config) {
    EXPECT_EQ(config.instances.size(), 1u);
    return config.instances.at(0);
  }
};

// ---- a good file ------------------------------------------------------------------------

TEST_F(Config, AGoodSystemWithEveryKindOfValue) {
  const auto config = parse(lines({
      "; a comment",                 // 1
      "# another comment",           // 2
      "[system]",                    // 3
      "name = demo",                 // 4
      "log_level = debug",           // 5
      "stop_timeout = 250ms",        // 6
      "duration = 2s",               // 7
      "strict_realtime = yes",       // 8
      "print_statistics = off",      // 9
      "on_failure = continue",       // 10
      "",                            // 11
      "[test_counter:count]",        // 12
      "rate_hz = 100 ; inline comment",
      "stop_after = 5",
      "[test_all_types:types]",
      "flag = on",
      "count = 0x10",
      "gain = -0.75",
      "mode = exact",
      "label = \"  spaced  \"",
      "timeout = 1.5s",
      "ids = 4, 5,",
      "  6",
      "  7",
      "weights = 1e-3",
      "tags = c, a",
      "device = /dev/zero",
      "log_level = warn",
      "on_failure = stop",
  }));
  EXPECT_EQ(config.name, "demo");
  EXPECT_EQ(config.file, "sys.ini");
  EXPECT_EQ(config.log_level, "debug");
  EXPECT_EQ(config.stop_timeout, 250ms);
  EXPECT_EQ(config.duration, 2s);
  EXPECT_TRUE(config.strict_realtime);
  EXPECT_FALSE(config.print_statistics);
  ASSERT_EQ(config.instances.size(), 2u);

  const auto& count = config.instances[0];
  EXPECT_EQ(count.name, "count");
  EXPECT_EQ(count.section, "count");
  EXPECT_EQ(count.component, "test_counter");
  EXPECT_EQ(count.period, 10ms);
  EXPECT_EQ(count.origin.describe(), "sys.ini:12");
  EXPECT_EQ(count.parameters.get<int>("stop_after"), 5);
  EXPECT_EQ(count.parameters.get<int>("system_stop_after"), 0);  // the default
  EXPECT_EQ(count.log_level, "debug");                           // from [system]
  EXPECT_EQ(count.on_failure, compage::FailurePolicy::continue_);  // from [system]
  ASSERT_NE(count.info, nullptr);
  EXPECT_TRUE(count.info->periodic);

  const auto& types = config.instances[1];
  const auto& p = types.parameters;
  EXPECT_TRUE(p.get<bool>("flag"));
  EXPECT_EQ(p.get<int>("count"), 16);
  EXPECT_EQ(p.get<int>("offset"), -3);  // the default
  EXPECT_DOUBLE_EQ(p.get<double>("gain"), -0.75);
  EXPECT_EQ(p.get<std::string>("mode"), "exact");
  EXPECT_EQ(p.get<std::string>("label"), "  spaced  ");
  EXPECT_EQ(p.get<Duration>("timeout"), 1500ms);
  EXPECT_EQ(p.get<compage::IntegerList>("ids"), (compage::IntegerList{4, 5, 6, 7}));
  EXPECT_EQ(p.get<compage::RealList>("weights"), (compage::RealList{1e-3}));
  EXPECT_EQ(p.get<compage::StringList>("tags"), (compage::StringList{"c", "a"}));
  EXPECT_EQ(p.get<std::string>("device"), "/dev/zero");
  EXPECT_EQ(types.log_level, "warn");
  EXPECT_EQ(types.on_failure, compage::FailurePolicy::stop);
  EXPECT_EQ(types.period, Duration(0));
}

TEST_F(Config, DefaultsOfASystem) {
  const auto config = parse(lines({"[test_worker:w]"}));
  EXPECT_EQ(config.name, "sys");  // the file's stem
  EXPECT_EQ(config.log_level, "info");
  EXPECT_EQ(config.stop_timeout, 5s);
  EXPECT_EQ(config.duration, Duration(0));
  EXPECT_FALSE(config.strict_realtime);
  EXPECT_TRUE(config.print_statistics);
  const auto& w = only_instance(config);
  EXPECT_EQ(w.on_failure, compage::FailurePolicy::stop);
  EXPECT_TRUE(w.thread.cpus.empty());
  EXPECT_EQ(w.thread.policy, compage::SchedPolicy::other);
  EXPECT_EQ(w.thread.priority, 0);
  EXPECT_FALSE(w.thread.mlock);
  EXPECT_EQ(w.replicas, 1u);
}

// `compage run` refuses a system with nothing to start: validation says so first.
TEST_F(Config, ASystemWithNothingToRunIsRefused) {
  const std::string none =
      "sys.ini: no instance to run: the file has no [component:instance] section (`compage list` shows the "
      "components, `compage config NAME` prints one)";
  EXPECT_EQ(error_of(""), none);
  EXPECT_EQ(error_of(" \n\t\n\n"), none);
  EXPECT_EQ(error_of(lines({"; nothing here", "[system]"})), none);
  EXPECT_EQ(error_of(lines({"[test_worker:a]", "enabled = false", "[test_worker:b]", "enabled = no"})),
            "sys.ini: no enabled instance to run: every instance has enabled = false (sys.ini:2, sys.ini:4)");
  EXPECT_EQ(error_of(lines({"[test_worker:a]"}), {"a.enabled=false"}),
            "sys.ini: no enabled instance to run: every instance has enabled = false (command line (--set "
            "a.enabled=false))");
  // Other errors are not followed by this one.
  EXPECT_EQ(error_of(lines({"[test_worker:a]", "iterations = x"})),
            "sys.ini:2: [test_worker:a] iterations: 'x' is not an integer");
  EXPECT_EQ(parse(lines({"[test_worker:a]", "enabled = false", "[test_worker:b]"})).instances.size(), 1u);
}

TEST_F(Config, AnUnterminatedQuoteIsRefused) {
  EXPECT_EQ(error_of(lines({"[system]", "name = \"demo", "[test_worker:w]"})),
            "sys.ini:2: [system] name: \"demo has an unterminated quote (close it with \" at the end of the "
            "value)");
  EXPECT_EQ(only_instance(parse(lines({"[system]", "name = \"demo\"", "[test_worker:w]"}))).name, "w");
  EXPECT_EQ(parse(lines({"[system]", "name = \"demo\"", "[test_worker:w]"})).name, "demo");
}

TEST_F(Config, SystemSectionAfterTheInstancesStillSetsTheirDefaults) {
  const auto config = parse(lines({"[test_worker:w]", "[system]", "log_level = error", "on_failure = continue"}));
  EXPECT_EQ(only_instance(config).log_level, "error");
  EXPECT_EQ(only_instance(config).on_failure, compage::FailurePolicy::continue_);
}

TEST_F(Config, PeriodOrRateOrDefaultRate) {
  EXPECT_EQ(only_instance(parse(lines({"[test_counter:c]", "period = 5ms"}))).period, 5ms);
  EXPECT_EQ(only_instance(parse(lines({"[test_counter:c]", "rate_hz = 1000"}))).period, 1ms);
  EXPECT_EQ(only_instance(parse(lines({"[test_counter:c]", "rate_hz = 0.5"}))).period, 2s);
  EXPECT_EQ(only_instance(parse(lines({"[test_ticker:t]"}))).period, 20ms);  // default_rate_hz = 50
  EXPECT_EQ(only_instance(parse(lines({"[test_ticker:t]", "rate_hz = 10"}))).period, 100ms);
}

TEST_F(Config, ThreadSettingsAreRead) {
  const auto config = parse(lines({"[test_worker:w]", "cpu = 0", "sched = fifo", "priority = 10", "mlock = true"}));
  const auto& w = only_instance(config);
  EXPECT_EQ(w.thread.cpus, (std::vector<int>{0}));
  EXPECT_EQ(w.thread.policy, compage::SchedPolicy::fifo);
  EXPECT_EQ(w.thread.priority, 10);
  EXPECT_TRUE(w.thread.mlock);
  EXPECT_EQ(only_instance(parse(lines({"[test_worker:w]", "sched = rr", "priority = 99"}))).thread.policy,
            compage::SchedPolicy::rr);
}

TEST_F(Config, WindowsLineEndingsAndAByteOrderMark) {
  EXPECT_EQ(only_instance(parse("[test_worker:w]\r\niterations = 3\r\n")).parameters.get<int>("iterations"), 3);
  const auto config = parse("\xEF\xBB\xBF[system]\nname = bom\n[test_worker:w]\n");
  EXPECT_EQ(config.name, "bom");
  EXPECT_EQ(only_instance(config).origin.describe(), "sys.ini:3");
}

// ---- enabled, replicas ------------------------------------------------------------------

TEST_F(Config, EnabledFalseSkipsTheSectionInEverySpelling) {
  for (const char* off : {"false", "no", "off", "0", "False"}) {
    const auto config = parse(lines({"[test_worker:a]", std::string("enabled = ") + off, "[test_worker:b]"}));
    ASSERT_EQ(config.instances.size(), 1u) << off;
    EXPECT_EQ(config.instances[0].name, "b");
  }
  for (const char* on : {"true", "yes", "on", "1"}) {
    EXPECT_EQ(parse(lines({"[test_worker:a]", std::string("enabled = ") + on})).instances.size(), 1u) << on;
  }
}

TEST_F(Config, ADisabledSectionIsStillValidated) {
  EXPECT_EQ(error_of(lines({"[test_worker:a]", "enabled = false", "iterations = lots"})),
            "sys.ini:3: [test_worker:a] iterations: 'lots' is not an integer");
}

TEST_F(Config, ReplicasAreNamedWithTheirIndex) {
  const auto config = parse(lines({"[test_worker:x]", "replicas = 3", "iterations = 9", "[test_worker:y]"}));
  ASSERT_EQ(config.instances.size(), 4u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& x = config.instances[i];
    EXPECT_EQ(x.name, "x#" + std::to_string(i));
    EXPECT_EQ(x.section, "x");
    EXPECT_EQ(x.replica, i);
    EXPECT_EQ(x.replicas, 3u);
    EXPECT_EQ(x.parameters.get<int>("iterations"), 9);
    EXPECT_EQ(x.origin.describe(), "sys.ini:1");
  }
  EXPECT_EQ(config.instances[3].name, "y");
}

TEST_F(Config, ReplicasOutOfRange) {
  EXPECT_EQ(error_of(lines({"[test_worker:x]", "replicas = 0"})),
            "sys.ini:2: [test_worker:x] replicas: 0 is below the minimum 1 (range 1..1024)");
  EXPECT_EQ(error_of(lines({"[test_worker:x]", "replicas = 1025"})),
            "sys.ini:2: [test_worker:x] replicas: 1025 is above the maximum 1024 (range 1..1024)");
}

// ---- every class of bad configuration -----------------------------------------------------

TEST_F(Config, UnknownSection) {
  const std::string expected =
      "expected [system], [dds], [topic:NAME], [process:NAME], [host:NAME] or [component:instance]";
  EXPECT_EQ(error_of(lines({"[system]", "[bogus]"})), "sys.ini:2: unknown section [bogus]: " + expected);
  EXPECT_EQ(error_of(lines({"[sytem]"})),
            "sys.ini:1: unknown section [sytem]: " + expected + " (did you mean 'system'?)");
  EXPECT_EQ(error_of(lines({"[:x]"})), "sys.ini:1: unknown section [:x]: " + expected);
  // A misspelt section kind reads as a component: the suggestion names the kind.
  EXPECT_EQ(error_of(lines({"[topc:x]"})),
            "sys.ini:1: [topc:x] unknown component 'topc' (did you mean 'topic'?)");
  EXPECT_EQ(error_of(lines({"[hots:x]"})),
            "sys.ini:1: [hots:x] unknown component 'hots' (did you mean 'host'?)");
}

TEST_F(Config, UnknownComponentWithASuggestion) {
  EXPECT_EQ(error_of(lines({"[system]", "", "[test_countr:c]", "rate_hz = 1"})),
            "sys.ini:3: [test_countr:c] unknown component 'test_countr' (did you mean 'test_counter'?)");
  EXPECT_EQ(error_of(lines({"[no_such_thing_at_all:c]"})),
            "sys.ini:1: [no_such_thing_at_all:c] unknown component 'no_such_thing_at_all'");
}

TEST_F(Config, UnknownKeyWithDidYouMean) {
  EXPECT_EQ(error_of(lines({"[test_counter:c]", "rate_hz = 10", "stop_afer = 3"})),
            "sys.ini:3: [test_counter:c] unknown key 'stop_afer' (did you mean 'stop_after'?)");
  EXPECT_EQ(error_of(lines({"[test_counter:c]", "period = 1s", "rate_hx = 10"})),
            "sys.ini:3: [test_counter:c] unknown key 'rate_hx' (did you mean 'rate_hz'?)");
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "replica = 2"})),
            "sys.ini:2: [test_worker:w] unknown key 'replica' (did you mean 'replicas'?)");
  EXPECT_EQ(error_of(lines({"[system]", "duraton = 1s"})),
            "sys.ini:2: [system] unknown key 'duraton' (did you mean 'duration'?)");
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "completely_unrelated = 1"})),
            "sys.ini:2: [test_worker:w] unknown key 'completely_unrelated'");
}

TEST_F(Config, WrongType) {
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "iterations = many"})),
            "sys.ini:2: [test_worker:w] iterations: 'many' is not an integer");
  EXPECT_EQ(error_of(lines({"[test_all_types:t]", "device = d", "flag = perhaps"})),
            "sys.ini:3: [test_all_types:t] flag: 'perhaps' is not a boolean (use true/false, yes/no, on/off or 1/0)");
  EXPECT_THAT(error_of(lines({"[test_all_types:t]", "device = d", "timeout = 10"})),
              HasSubstr("sys.ini:3: [test_all_types:t] timeout: '10' has no unit"));
  EXPECT_THAT(error_of(lines({"[test_all_types:t]", "device = d", "weights = 1, x"})),
              HasSubstr("sys.ini:3: [test_all_types:t] weights: element 2 of the list: 'x' is not a number"));
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "enabled = maybe"})),
            "sys.ini:2: [test_worker:w] enabled: 'maybe' is not a boolean (use true/false, yes/no, on/off or 1/0)");
  EXPECT_THAT(error_of(lines({"[system]", "stop_timeout = soon"})), HasSubstr("sys.ini:2: [system] stop_timeout:"));
}

TEST_F(Config, OutOfRangeAndNotAChoice) {
  EXPECT_EQ(error_of(lines({"[test_all_types:t]", "device = d", "count = 101"})),
            "sys.ini:3: [test_all_types:t] count: 101 is above the maximum 100 (range 0..100)");
  EXPECT_EQ(error_of(lines({"[test_all_types:t]", "device = d", "gain = -1.5"})),
            "sys.ini:3: [test_all_types:t] gain: -1.5 is below the minimum -1 (range -1..1)");
  EXPECT_EQ(error_of(lines({"[test_all_types:t]", "device = d", "timeout = 20s"})),
            "sys.ini:3: [test_all_types:t] timeout: 20s is above the maximum 10s (range 1ms..10s)");
  EXPECT_EQ(error_of(lines({"[test_all_types:t]", "device = d", "mode = exakt"})),
            "sys.ini:3: [test_all_types:t] mode: 'exakt' is not one of: fast, exact, lazy (did you mean 'exact'?)");
  EXPECT_EQ(error_of(lines({"[test_all_types:t]", "device = d", "ids = 1, 2000"})),
            "sys.ini:3: [test_all_types:t] ids: 2000 is above the maximum 1000 (range 0..1000)");
  EXPECT_EQ(error_of(lines({"[test_counter:c]", "rate_hz = 2e6"})),
            "sys.ini:2: [test_counter:c] rate_hz: 2e+06 is above the maximum 1e+06 (range 1e-06..1e+06)");
  EXPECT_THAT(error_of(lines({"[test_counter:c]", "period = 0s"})),
              HasSubstr("sys.ini:2: [test_counter:c] period: 0s is below the minimum 1ns"));
  EXPECT_THAT(error_of(lines({"[system]", "log_level = loud"})),
              HasSubstr("sys.ini:2: [system] log_level: 'loud' is not one of: trace, debug, info, warn"));
  EXPECT_THAT(error_of(lines({"[test_worker:w]", "on_failure = ignore"})),
              HasSubstr("sys.ini:2: [test_worker:w] on_failure: 'ignore' is not one of: stop, continue"));
}

TEST_F(Config, DuplicateInstanceName) {
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "", "[test_recorder:w]", "event_file = x"})),
            "sys.ini:3: [test_recorder:w] duplicate instance name 'w' (first defined at sys.ini:1)");
}

TEST_F(Config, DuplicateKey) {
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "iterations = 1", "iterations = 2"})),
            "sys.ini:3: key 'iterations' is set twice in [test_worker:w] (first at line 2)");
}

TEST_F(Config, DuplicateSection) {
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "iterations = 1", "[test_worker:w]", "iterations = 2"})),
            "sys.ini:3: section [test_worker:w] appears twice (first at line 1)");
  EXPECT_EQ(error_of(lines({"[system]", "[system]"})), "sys.ini:2: section [system] appears twice (first at line 1)");
}

TEST_F(Config, BadInstanceNames) {
  EXPECT_EQ(error_of(lines({"[test_worker:x#0]"})),
            "sys.ini:1: [test_worker:x#0] instance name 'x#0' must be letters, digits, '_' or '-'");
  EXPECT_EQ(error_of(lines({"[test_worker:]"})),
            "sys.ini:1: [test_worker:] instance name '' must be letters, digits, '_' or '-'");
  EXPECT_EQ(error_of(lines({"[test_worker:two words]"})),
            "sys.ini:1: [test_worker:two words] instance name 'two words' must be letters, digits, '_' or '-'");
}

TEST_F(Config, KeyOutsideASection) {
  EXPECT_EQ(error_of(lines({"; first a comment", "rate_hz = 10", "[test_counter:c]"})),
            "sys.ini:2: key 'rate_hz' is outside any section (start with e.g. [system])");
}

TEST_F(Config, SyntaxErrors) {
  EXPECT_EQ(error_of(lines({"[system]", "name = x", "this line means nothing"})),
            "sys.ini:3: syntax error: expected '[section]', 'key = value' or a comment");
  // The syntax error comes first; what follows from it may be reported after it.
  EXPECT_EQ(error_of(lines({"[system", "name = x"})).rfind(
                "sys.ini:1: syntax error: expected '[section]', 'key = value' or a comment", 0),
            0u);
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "= 5"})), "sys.ini:2: syntax error: the key before '=' is missing");
}

TEST_F(Config, IndentedKeyAfterAKeyIsNotSilentlyAContinuation) {
  EXPECT_EQ(error_of(lines({"[test_all_types:t]", "device = d", "  count = 5"})),
            "sys.ini:3: this indented line continues the value of 'device' above it; remove the indentation if "
            "it is meant as a key of its own");
}

TEST_F(Config, OverlongLine) {
  // 196 characters are accepted in full; 197 are refused, naming the line.
  const std::string prefix = "label = \"";
  const std::string fits = prefix + std::string(196 - prefix.size() - 1, 'x') + "\"";
  ASSERT_EQ(fits.size(), 196u);
  const auto config = parse(lines({"[test_all_types:t]", "device = d", fits}));
  EXPECT_EQ(only_instance(config).parameters.get<std::string>("label"), std::string(196 - prefix.size() - 1, 'x'));

  const std::string too_long = prefix + std::string(197 - prefix.size() - 1, 'x') + "\"";
  EXPECT_EQ(error_of(lines({"[test_all_types:t]", "device = d", too_long})),
            "sys.ini:3: line is 197 characters long, the limit is 196 (continue a long value on indented lines)");
}

TEST_F(Config, OverlongNames) {
  const std::string long_key(50, 'k');
  EXPECT_THAT(error_of(lines({"[test_worker:w]", long_key + " = 1"})),
              HasSubstr("sys.ini:2: key '" + long_key + "' is longer than 49 characters"));
  const std::string long_instance(60, 'i');
  EXPECT_THAT(error_of(lines({"[test_worker:" + long_instance + "]"})),
              HasSubstr("sys.ini:1: section name 'test_worker:" + long_instance + "' is longer than 49 characters"));
}

TEST_F(Config, BinaryContent) {
  EXPECT_EQ(error_of(std::string("[sys\0tem]\n", 10)),
            "sys.ini: not a text file (control byte 0x00 at offset 4); is it a binary file?");
  EXPECT_EQ(error_of("\x7f" "ELF\x02\x01\x01"),
            "sys.ini: not a text file (control byte 0x02 at offset 4); is it a binary file?");
}

TEST_F(Config, RateOnAFreeRunningComponent) {
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "rate_hz = 10"})),
            "sys.ini:2: [test_worker:w] unknown key 'rate_hz'; 'test_worker' is free-running, only periodic "
            "components have a rate");
  EXPECT_THAT(error_of(lines({"[test_worker:w]", "period = 10ms"})),
              HasSubstr("sys.ini:2: [test_worker:w] unknown key 'period'; 'test_worker' is free-running"));
}

TEST_F(Config, PeriodicComponentWithoutARate) {
  EXPECT_EQ(error_of(lines({"[system]", "[test_counter:c]", "stop_after = 1"})),
            "sys.ini:2: [test_counter:c] periodic component 'test_counter' needs rate_hz or period");
}

TEST_F(Config, RateAndPeriodTogether) {
  EXPECT_EQ(error_of(lines({"[test_counter:c]", "rate_hz = 10", "period = 100ms"})),
            "sys.ini:3: [test_counter:c] set either rate_hz or period, not both");
}

TEST_F(Config, SchedulingInconsistencies) {
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "sched = fifo"})),
            "sys.ini:2: [test_worker:w] sched = fifo needs a priority between 1 and 99");
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "iterations = 1", "sched = rr", "priority = 0"})),
            "sys.ini:3: [test_worker:w] sched = rr needs a priority between 1 and 99");
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "priority = 5"})),
            "sys.ini:2: [test_worker:w] priority needs sched = fifo or rr (sched = other has no priority)");
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "sched = fifo", "priority = 100"})),
            "sys.ini:3: [test_worker:w] priority: 100 is above the maximum 99 (range 0..99)");
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "sched = batch"})),
            "sys.ini:2: [test_worker:w] sched: 'batch' is not one of: other, fifo, rr");
}

TEST_F(Config, CpuOutOfRange) {
  const long cpus = sysconf(_SC_NPROCESSORS_CONF);
  const std::string last = std::to_string(cpus - 1);
  EXPECT_EQ(only_instance(parse(lines({"[test_worker:w]", "cpu = 0, " + last}))).thread.cpus.back(), cpus - 1);
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "cpu = 0, " + std::to_string(cpus)})),
            "sys.ini:2: [test_worker:w] cpu: CPU " + std::to_string(cpus) + " does not exist on this machine (CPUs 0-" +
                last + ")");
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "cpu = -1"})),
            "sys.ini:2: [test_worker:w] cpu: -1 is below the minimum 0 (range 0..1023)");
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "cpu = 1024"})),
            "sys.ini:2: [test_worker:w] cpu: 1024 is above the maximum 1023 (range 0..1023)");
}

TEST_F(Config, RequiredKeyMissing) {
  EXPECT_EQ(error_of(lines({"[system]", "[test_recorder:r]"})),
            "sys.ini:2: [test_recorder:r] required key 'event_file' is missing (string, required: file the test "
            "reads this instance's events from)");
}

TEST_F(Config, EveryProblemIsReportedTogether) {
  const std::string message = error_of(lines({
      "[test_worker:w]",        // 1
      "iterations = x",         // 2
      "[test_counter:c]",       // 3
      "rate_hz = 10",           // 4
      "stop_afer = 1",          // 5
      "[bogus]",                // 6
  }));
  EXPECT_THAT(message, HasSubstr("sys.ini:2: [test_worker:w] iterations: 'x' is not an integer"));
  EXPECT_THAT(message, HasSubstr("sys.ini:5: [test_counter:c] unknown key 'stop_afer'"));
  EXPECT_THAT(message, HasSubstr("sys.ini:6: unknown section [bogus]"));
  EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 2) << message;
}

// ---- files on disk ------------------------------------------------------------------------

TEST_F(Config, LoadsAFile) {
  const auto file = dir.write("plant.ini", lines({"[test_worker:w]", "iterations = 4"}));
  const auto config = compage::load_system_config(file, registry);
  EXPECT_EQ(config.name, "plant");
  EXPECT_EQ(config.file, file.string());
  EXPECT_EQ(only_instance(config).origin.describe(), file.string() + ":1");
}

TEST_F(Config, ErrorsInAFileNameItsPath) {
  const auto file = dir.write("bad.ini", lines({"[test_worker:w]", "iterations = -"}));
  EXPECT_EQ(error_message([&] { (void)compage::load_system_config(file, registry); }),
            file.string() + ":2: [test_worker:w] iterations: '-' is not an integer");
}

TEST_F(Config, MissingFile) {
  const auto file = dir / "absent.ini";
  EXPECT_EQ(error_message([&] { (void)compage::load_system_config(file, registry); }),
            file.string() + ": cannot open: No such file or directory");
}

TEST_F(Config, ADirectory) {
  EXPECT_EQ(error_message([&] { (void)compage::load_system_config(dir.path(), registry); }),
            dir.path().string() + ": is a directory, not a configuration file");
}

TEST_F(Config, BinaryFile) {
  const auto file = dir.write("image.ini", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  EXPECT_EQ(error_message([&] { (void)compage::load_system_config(file, registry); }),
            file.string() + ": not a text file (control byte 0x1a at offset 6); is it a binary file?");
}

TEST_F(Config, EmptyFileOnDisk) {
  const auto file = dir.write("empty.ini", "");
  EXPECT_EQ(error_message([&] { (void)compage::load_system_config(file, registry); }),
            file.string() +
                ": no instance to run: the file has no [component:instance] section (`compage list` "
                "shows the components, `compage config NAME` prints one)");
}

// Reading a file without permission. Root reads anything, so as root the check runs in a
// child process that has dropped to an unprivileged user first.
TEST_F(Config, UnreadableFile) {
  const auto file = dir.write("secret.ini", lines({"[test_worker:w]"}));
  ASSERT_EQ(::chmod(file.c_str(), 0), 0);
  const std::string expected = file.string() + ": cannot open: Permission denied";
  if (::geteuid() != 0) {
    EXPECT_EQ(error_message([&] { (void)compage::load_system_config(file, registry); }), expected);
    return;
  }
  ASSERT_EQ(::chmod(dir.path().c_str(), 0755), 0);  // let the unprivileged user reach the file
  EXPECT_EXIT(
      {
        if (::setgid(65534) != 0 || ::setuid(65534) != 0) std::_Exit(3);
        try {
          (void)compage::load_system_config(file, registry);
        } catch (const compage::Error& e) {
          std::fputs(e.what(), stderr);
          std::_Exit(e.what() == expected ? 0 : 4);
        }
        std::_Exit(5);
      },
      testing::ExitedWithCode(0), "cannot open: Permission denied");
}

// ---- --set overrides ----------------------------------------------------------------------

TEST_F(Config, OverrideReplacesAValue) {
  const auto config = parse(lines({"[test_worker:w]", "iterations = 4"}), {"w.iterations=7"});
  EXPECT_EQ(only_instance(config).parameters.get<int>("iterations"), 7);
}

TEST_F(Config, OverrideAddsAKeyAndAcceptsTheFullSectionName) {
  EXPECT_EQ(only_instance(parse(lines({"[test_worker:w]"}), {"test_worker:w.iterations = 8"})).parameters.get<int>("iterations"),
            8);
  EXPECT_EQ(only_instance(parse(lines({"[test_counter:c]"}), {"c.rate_hz=50"})).period, 20ms);
}

TEST_F(Config, OverrideOfSystemKeysWithoutASystemSection) {
  const auto config = parse(lines({"[test_worker:w]"}), {"system.duration=3s", "system.log_level=trace"});
  EXPECT_EQ(config.duration, 3s);
  EXPECT_EQ(only_instance(config).log_level, "trace");
}

TEST_F(Config, OverrideMakesABadFileGood) {
  EXPECT_EQ(only_instance(parse(lines({"[test_worker:w]", "iterations = x"}), {"w.iterations=1"})).parameters.get<int>("iterations"),
            1);
}

TEST_F(Config, OverrideOfAnUnknownInstance) {
  EXPECT_EQ(error_of(lines({"[test_worker:worker]"}), {"wroker.iterations=1"}),
            "command line: --set 'wroker.iterations=1': no instance 'wroker' in sys.ini (did you mean 'worker'?)");
  EXPECT_EQ(error_of(lines({"[test_worker:worker]"}), {"other.iterations=1"}),
            "command line: --set 'other.iterations=1': no instance 'other' in sys.ini");
}

TEST_F(Config, OverrideWithBadSyntax) {
  for (const char* text : {"novalue", "w.iterations", "iterations=1", ".iterations=1", "w.=1", "w=1.5"}) {
    EXPECT_EQ(error_of(lines({"[test_worker:w]"}), {text}),
              std::string("command line: --set '") + text +
                  "' must look like instance.key=value (or system.key=value)")
        << text;
  }
}

TEST_F(Config, OverrideWithTheWrongTypeOrAnUnknownKey) {
  EXPECT_EQ(error_of(lines({"[test_worker:w]", "iterations = 4"}), {"w.iterations=abc"}),
            "command line (--set w.iterations=abc): [test_worker:w] iterations: 'abc' is not an integer");
  EXPECT_EQ(error_of(lines({"[test_worker:w]"}), {"w.iteration=2"}),
            "command line (--set w.iteration=2): [test_worker:w] unknown key 'iteration' (did you mean 'iterations'?)");
  EXPECT_EQ(error_of(lines({"[test_worker:w]"}), {"system.duration=forever"}),
            "command line (--set system.duration=forever): [system] duration: 'forever' is not a duration (write a "
            "number and a unit: 10ms, 1.5s)");
}

// ---- schemas, did-you-mean, default sections -----------------------------------------------

TEST(DidYouMean, SuggestsCloseWordsOnly) {
  const std::vector<std::string> keys = {"rate_hz", "period", "replicas", "enabled"};
  EXPECT_EQ(compage::did_you_mean("rate_hx", keys), " (did you mean 'rate_hz'?)");
  EXPECT_EQ(compage::did_you_mean("RATE_HZ", keys), " (did you mean 'rate_hz'?)");
  EXPECT_EQ(compage::did_you_mean("perod", keys), " (did you mean 'period'?)");
  EXPECT_EQ(compage::did_you_mean("enabeld", keys), " (did you mean 'enabled'?)");
  EXPECT_EQ(compage::did_you_mean("xyz", keys), "");
  EXPECT_EQ(compage::did_you_mean("something_else", keys), "");
  EXPECT_EQ(compage::did_you_mean("rate_hz", {}), "");
}

TEST(Schemas, BuiltinKeysAreDeclared) {
  const auto names = [](const compage::Schema& schema) {
    std::vector<std::string> out;
    for (const auto& p : schema) out.push_back(p.name());
    return out;
  };
  EXPECT_THAT(names(compage::builtin_instance_schema()),
              testing::UnorderedElementsAre("enabled", "replicas", "cpu", "sched", "priority", "mlock", "log_level",
                                            "on_failure", "process", "process_per_replica", "host", "restart",
                                            "restart_backoff", "max_restarts"));
  EXPECT_THAT(names(compage::periodic_schema()), testing::UnorderedElementsAre("rate_hz", "period"));
  EXPECT_THAT(names(compage::system_schema()),
              testing::UnorderedElementsAre("name", "log_level", "stop_timeout", "duration",
                                            "strict_realtime", "print_statistics", "on_failure", "join"));
}

TEST_F(Config, DefaultSectionOfEveryTestComponentIsAValidConfiguration) {
  for (const auto& component : registry.components()) {
    if (component.name.rfind("test_", 0) != 0) continue;
    const std::string text = compage::default_section(component, "sample");
    EXPECT_THAT(text, HasSubstr("[" + component.name + ":sample]")) << component.name;
    EXPECT_THAT(text, HasSubstr(component.summary)) << component.name;
    compage::SystemConfig config;
    EXPECT_NO_THROW(config = compage::parse_system_config(text, component.name + ".ini", registry))
        << component.name << ":\n" << text;
    ASSERT_EQ(config.instances.size(), 1u) << text;
    // Every declared parameter gets its documented default back.
    for (const auto& p : *component.schema) {
      EXPECT_EQ(config.instances[0].parameters.value(p.name()), p.default_value()) << component.name << "." << p.name();
    }
    // With the default instance name too (shortened where the section would be too long).
    EXPECT_NO_THROW((void)compage::parse_system_config(compage::default_section(component), "d.ini", registry))
        << component.name;
    for (std::string_view rest = text; !rest.empty();) {
      const auto end = rest.find('\n');
      EXPECT_LE(rest.substr(0, end).size(), 196u) << component.name << ": a line too long to read back";
      rest = end == std::string_view::npos ? std::string_view{} : rest.substr(end + 1);
    }
  }
}

TEST_F(Config, DefaultSectionDocumentsEveryParameter) {
  const auto* info = registry.find("test_all_types");
  ASSERT_NE(info, nullptr);
  const std::string text = compage::default_section(*info);
  EXPECT_THAT(text, HasSubstr("[test_all_types:test_all_types]"));
  EXPECT_THAT(text, HasSubstr("; an integer in a range (integer, 0..100)\ncount = 5\n"));
  EXPECT_THAT(text, HasSubstr("(string, one of: fast, exact, lazy)\nmode = fast\n"));
  EXPECT_THAT(text, HasSubstr("timeout = 250ms\n"));
  EXPECT_THAT(text, HasSubstr("ids = 1, 2, 3\n"));
  EXPECT_THAT(text, HasSubstr("(string, required)\ndevice = /dev/null\n"));
  EXPECT_THAT(text, HasSubstr(";replicas = 1\n"));  // built-in keys, commented out
  EXPECT_THAT(text, Not(HasSubstr("rate_hz")));    // free-running
  const auto* counter = registry.find("test_counter");
  ASSERT_NE(counter, nullptr);
  EXPECT_THAT(compage::default_section(*counter), HasSubstr("\nrate_hz = 10\n"));
  const auto* ticker = registry.find("test_ticker");
  ASSERT_NE(ticker, nullptr);
  EXPECT_THAT(compage::default_section(*ticker), HasSubstr("\nrate_hz = 50\n"));
}

}  // namespace
