// Ports wired to icom topics through the .ini: validation of the wiring (every class of
// mistake names file:line), and real message flow through compage's Context: PUB-SUB,
// PUSH-PULL shared by replicas, REQ-REP with several requesters, and shm between two real
// `compage run` processes.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <map>
#include <set>

#include <spdlog/sinks/null_sink.h>

#include "compage/config.hpp"
#include "compage/system.hpp"
#include "icom/shm_names.hpp"
#include "test_support.hpp"

extern char** environ;

namespace {

using compage_test::error_message;
using compage_test::spawn;
using compage_test::TempDir;
using compage_test::wait_exit;
using ::testing::HasSubstr;

compage::ComponentRegistry& registry() {
  auto& r = compage::ComponentRegistry::global();
  r.load(COMPAGE_TEST_PORTS_PLUGIN);
  return r;
}

compage::SystemConfig parse(const std::string& text) {
  return compage::parse_system_config(text, "wiring.ini", registry());
}

std::string parse_error(const std::string& text) {
  return error_message([&] { (void)parse(text); });
}

TEST(Wiring, TopicsAreResolvedFromTheirSections) {
  const auto config = parse(
      "[number_source:src]\nout.out = numbers\n"
      "[number_sink:sink]\nin.in = numbers\nwait.in = busy_poll\n"
      "[topic:numbers]\ndepth = 4\npolicy = block\n");
  ASSERT_EQ(config.topics.size(), 1u);
  const auto* topic = config.topic("numbers");
  ASSERT_NE(topic, nullptr);
  EXPECT_EQ(topic->options.transport, icom::Transport::inproc);  // auto, one process
  EXPECT_EQ(topic->options.depth, 4u);
  EXPECT_EQ(topic->options.policy, icom::Policy::block);
  EXPECT_EQ(config.instances[1].waits.at("in"), icom::WaitStrategy::busy_poll);
}

TEST(Wiring, UnwiredOutputsGetADefaultTopic) {
  const auto config = parse("[number_source:src]\n");
  ASSERT_EQ(config.topics.size(), 1u);
  EXPECT_EQ(config.topics[0].name, "src/out");
}

TEST(Wiring, ExternalTopicsGoThroughSharedMemory) {
  const auto config = parse("[number_sink:sink]\nin.in = numbers\n[topic:numbers]\nexternal = true\n");
  EXPECT_EQ(config.topic("numbers")->options.transport, icom::Transport::shm);
}

TEST(Wiring, SubscriberWithoutPublisherNamesThePort) {
  const auto message = parse_error("[number_sink:sink]\nin.in = numbers\n");
  EXPECT_THAT(message, HasSubstr("topic 'numbers'"));
  EXPECT_THAT(message, HasSubstr("subscriber 'in' of [number_sink:sink] (wiring.ini:2)"));
  EXPECT_THAT(message, HasSubstr("external = true"));
}

TEST(Wiring, TwoMessageTypesOnOneTopic) {
  const auto message = parse_error("[number_source:src]\nout.out = t\n[text_sink:text]\nin.in = t\n");
  EXPECT_THAT(message, HasSubstr("carries two message types"));
  EXPECT_THAT(message, HasSubstr("ports_test::Number"));
  EXPECT_THAT(message, HasSubstr("ports_test::Text"));
  EXPECT_THAT(message, HasSubstr("wiring.ini:4"));
}

TEST(Wiring, MixedPatternsOnOneTopic) {
  const auto message = parse_error("[number_source:src]\nout.out = t\n[number_puller:pull]\nin.in = t\n");
  EXPECT_THAT(message, HasSubstr("mixes patterns"));
  EXPECT_THAT(message, HasSubstr("publisher 'out' of [number_source:src] (wiring.ini:2)"));
  EXPECT_THAT(message, HasSubstr("puller 'in' of [number_puller:pull] (wiring.ini:4)"));
}

TEST(Wiring, UnknownTransportNamesKeyAndChoices) {
  const auto message = parse_error(
      "[number_source:src]\nout.out = t\n[number_sink:s]\nin.in = t\n[topic:t]\ntransport = pigeon\n");
  EXPECT_THAT(message, HasSubstr("wiring.ini:6: [topic:t] transport:"));
  EXPECT_THAT(message, HasSubstr("pigeon"));
  EXPECT_THAT(message, HasSubstr("shm"));
}

TEST(Wiring, UnknownTopicKeySuggests) {
  const auto message = parse_error("[number_source:src]\nout.out = t\n[topic:t]\ndepht = 2\n");
  EXPECT_THAT(message, HasSubstr("wiring.ini:4: [topic:t] unknown key 'depht' (did you mean 'depth'?)"));
}

TEST(Wiring, InprocCannotBeExternal) {
  const auto message = parse_error("[number_sink:s]\nin.in = t\n[topic:t]\ntransport = inproc\nexternal = true\n");
  EXPECT_THAT(message, HasSubstr("inproc cannot reach endpoints outside this process"));
}

TEST(Wiring, UnusedTopicSectionIsAnError) {
  const auto message = parse_error("[number_source:src]\nout.out = numbers\n[topic:numbrs]\ndepth = 2\n");
  EXPECT_THAT(message, HasSubstr("wiring.ini:3: [topic:numbrs] no port is wired to this topic (did you mean 'numbers'?)"));
}

TEST(Wiring, WrongDirectionAndUnknownPort) {
  EXPECT_THAT(parse_error("[number_source:src]\nin.out = t\n"),
              HasSubstr("wiring.ini:2: [number_source:src] in.out: port 'out' is an output, publisher; wire it with out.out"));
  EXPECT_THAT(parse_error("[number_sink:s]\nin.inn = t\n"),
              HasSubstr("wiring.ini:2: [number_sink:s] in.inn: component 'number_sink' has no port 'inn' (did you mean 'in'?)"));
  EXPECT_THAT(parse_error("[number_sink:s]\nin.in = t\nwait.in = sometimes\n[number_source:x]\nout.out = t\n"),
              HasSubstr("wiring.ini:3: [number_sink:s] wait.in:"));
}

TEST(Wiring, UnconnectedInput) {
  EXPECT_THAT(parse_error("[number_sink:s]\n"),
              HasSubstr("wiring.ini:1: [number_sink:s] input 'in' (subscriber of ports_test::Number) is not connected"));
}

TEST(Wiring, RequestReplyTopicsNeverDropRequests) {
  const auto config = parse("[adder_server:s]\nin.service = add\n[adder_client:c]\nout.service = add\n");
  EXPECT_EQ(config.topic("add")->options.policy, icom::Policy::block);
  EXPECT_THAT(parse_error("[adder_server:s]\nin.service = add\n[adder_client:c]\nout.service = add\n"
                          "[topic:add]\npolicy = keep_latest\n"),
              HasSubstr("wiring.ini:6: [topic:add] policy = keep_latest would drop queued requests"));
}

TEST(Wiring, BadTopicName) {
  EXPECT_THAT(parse_error("[number_source:src]\nout.out = a b\n"), HasSubstr("'a b' is not a topic name"));
}

TEST(WiringRun, PushPullSharesTheWorkAmongReplicasExactlyOnce) {
  TempDir dir;
  const auto events = dir / "events";
  auto config = parse(
      "[system]\nduration = 20s\n"
      "[number_pusher:push]\ncount = 200\nout.out = work\n"
      "[number_puller:pull]\nreplicas = 2\nin.in = work\nevent_file = " + compage_test::quoted(events) + "\n"
      "[topic:work]\npolicy = block\ndepth = 2\n");
  compage::System system(std::move(config), std::make_shared<spdlog::sinks::null_sink_mt>());
  system.start();
  ASSERT_TRUE(compage_test::eventually([&] { return compage_test::read_lines(events).size() >= 200; }));
  EXPECT_TRUE(system.stop().clean());
  std::map<std::string, int> per_puller;
  std::multiset<std::string> values;
  for (const auto& line : compage_test::read_lines(events)) {
    std::istringstream words(line);
    std::string event, instance, value;
    words >> event >> instance >> value;
    ++per_puller[instance];
    values.insert(value);
  }
  EXPECT_EQ(values.size(), 200u);
  for (int i = 0; i < 200; ++i) EXPECT_EQ(values.count(std::to_string(i)), 1u) << "value " << i;
  EXPECT_EQ(per_puller.size(), 2u) << "both replicas pulled work";
}

TEST(WiringRun, RequestReplyWithSeveralRequesters) {
  TempDir dir;
  const auto events = dir / "events";
  auto config = parse(
      "[adder_server:server]\nin.service = adder\n"
      "[adder_client:client]\nreplicas = 3\ncount = 30\nout.service = adder\nevent_file = " +
      compage_test::quoted(events) + "\n");
  compage::System system(std::move(config), std::make_shared<spdlog::sinks::null_sink_mt>());
  system.start();
  ASSERT_TRUE(compage_test::eventually([&] { return compage_test::read_lines(events).size() >= 90; }));
  EXPECT_TRUE(system.stop().clean());
  EXPECT_EQ(compage_test::events_named(events, "reply_ok").size(), 90u);
  EXPECT_TRUE(compage_test::events_named(events, "reply_bad").empty()) << compage_test::read_file(events);
}

TEST(WiringRun, StopWakesComponentsBlockedInReceive) {
  auto config = parse("[system]\nstop_timeout = 2s\n[number_sink:sink]\nin.in = quiet\n[topic:quiet]\nexternal = true\n");
  compage::System system(std::move(config), std::make_shared<spdlog::sinks::null_sink_mt>());
  system.start();
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(system.stop().clean());
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
}

// Two real `compage run` processes sharing a topic through POSIX shared memory.

TEST(WiringRun, TwoProcessesOverSharedMemory) {
  TempDir dir;
  const std::string system = compage_test::unique("wiring");
  const auto events = dir / "events";
  const std::string topic = "[topic:numbers]\ntransport = shm\nexternal = true\n";
  // Two runs of one system, meant to meet: both join (a second run is refused otherwise).
  const auto producer =
      dir.write("producer.ini", "[system]\nname = " + system +
                                    "\njoin = true\n[number_source:src]\nout.out = numbers\n" + topic);
  const auto consumer = dir.write(
      "consumer.ini", "[system]\nname = " + system +
                          "\njoin = true\nduration = 3s\n[number_sink:sink]\nin.in = numbers\nevent_file = " +
                          compage_test::quoted(events) + "\n" + topic);
  const std::string plugins = compage_test::fs::path(COMPAGE_TEST_PORTS_PLUGIN).parent_path().string();
  const pid_t p = spawn({COMPAGE_TEST_CLI, "run", producer.string(), "-P", plugins}, dir / "producer.log");
  const pid_t c = spawn({COMPAGE_TEST_CLI, "run", consumer.string(), "-P", plugins}, dir / "consumer.log");
  ASSERT_GT(p, 0);
  ASSERT_GT(c, 0);
  EXPECT_EQ(wait_exit(c, std::chrono::seconds(30)), 0) << compage_test::read_file(dir / "consumer.log");
  kill(p, SIGTERM);
  EXPECT_EQ(wait_exit(p, std::chrono::seconds(30)), 0) << compage_test::read_file(dir / "producer.log");
  EXPECT_GT(compage_test::events_named(events, "got").size(), 100u) << "3 s at 200 Hz";
  EXPECT_THAT(icom::shm_segments(system), testing::IsEmpty()) << "left behind";
}

// The shipped demo systems, as a user runs them.
TEST(DemoSystems, InprocDemoDeliversEveryReading) {
  TempDir dir;
  const auto log = dir / "demo.log";
  const pid_t pid = spawn({COMPAGE_TEST_CLI, "run", COMPAGE_TEST_SOURCE_DIR "/configs/demo.ini", "--set",
                           "gen.rate_hz=200", "--set", "system.name=" + compage_test::unique("demo-test")},
                          log);
  ASSERT_GT(pid, 0);
  EXPECT_EQ(wait_exit(pid, std::chrono::seconds(30)), 0) << compage_test::read_file(log);
  EXPECT_THAT(compage_test::read_file(log), HasSubstr("total: 60 readings received, 0 lost"));
}

TEST(DemoSystems, SplitDemoCrossesProcessesThroughSharedMemory) {
  TempDir dir;
  const std::string name = "system.name=" + compage_test::unique("demo-split-test");
  const pid_t producer = spawn({COMPAGE_TEST_CLI, "run", COMPAGE_TEST_SOURCE_DIR "/configs/demo-producer.ini", "--set",
                                name, "--set", "gen.rate_hz=200"},
                               dir / "producer.log");
  const pid_t consumer =
      spawn({COMPAGE_TEST_CLI, "run", COMPAGE_TEST_SOURCE_DIR "/configs/demo-consumer.ini", "--set", name},
            dir / "consumer.log");
  ASSERT_GT(producer, 0);
  ASSERT_GT(consumer, 0);
  EXPECT_EQ(wait_exit(consumer, std::chrono::seconds(30)), 0) << compage_test::read_file(dir / "consumer.log");
  kill(producer, SIGTERM);
  EXPECT_EQ(wait_exit(producer, std::chrono::seconds(30)), 0) << compage_test::read_file(dir / "producer.log");
  const auto consumed = compage_test::read_file(dir / "consumer.log");
  EXPECT_THAT(consumed, HasSubstr("received the 40 readings expected"));
  EXPECT_THAT(consumed, HasSubstr("0 lost"));
}

}  // namespace

namespace {
// Every shipped configuration validates (the stereo ones where the stereo plugin is built).
TEST(DemoSystems, EveryShippedConfigValidates) {
  TempDir dir;
  const bool stereo_built =
      compage_test::fs::exists(compage_test::fs::path(COMPAGE_TEST_CLI).parent_path().parent_path() / "lib" /
                               "compage" / "stereo.so");
  int checked = 0;
  for (const auto& entry : compage_test::fs::directory_iterator(COMPAGE_TEST_SOURCE_DIR "/configs")) {
    if (entry.path().extension() != ".ini") continue;
    const std::string name = entry.path().filename().string();
    if (name.rfind("stereo", 0) == 0 && !stereo_built) continue;
    const auto log = dir / (name + ".log");
    const pid_t pid = spawn({COMPAGE_TEST_CLI, "validate", entry.path().string()}, log);
    EXPECT_EQ(wait_exit(pid, std::chrono::seconds(30)), 0) << name << "\n" << compage_test::read_file(log);
    ++checked;
  }
  EXPECT_GE(checked, 6);
}
}  // namespace
