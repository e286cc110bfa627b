// `compage status` against a running system: real `compage run` processes (a process group
// and the main process), asked over their control endpoints (REQ-REP over shm); the JSON
// document checked against the known system, a restart counted, malformed requests answered
// with errors, and a system that is not running reported as such without leaving anything in
// the shm directory (icom::shm_directory()).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <thread>

#include <nlohmann/json.hpp>

#include "compage/config.hpp"
#include "compage/system.hpp"
#include "icom/shm_names.hpp"
#include "runtime/control_protocol.hpp"
#include "test_support.hpp"

namespace {

using compage_test::spawn;
using compage_test::TempDir;
using compage_test::wait_exit;
using ::testing::HasSubstr;
using json = nlohmann::json;
using namespace std::chrono_literals;
namespace fs = compage_test::fs;

const std::string plugins = fs::path(COMPAGE_TEST_PORTS_PLUGIN).parent_path().string();

using compage_test::unique;

struct Output {
  int code = -1;
  std::string text;
};

Output run_cli(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all{COMPAGE_TEST_CLI};
  all.insert(all.end(), args.begin(), args.end());
  const pid_t pid = spawn(all, log);
  Output out;
  out.code = wait_exit(pid, 30s);
  out.text = compage_test::read_file(log);
  return out;
}

const json* named(const json& array, const std::string& name) {
  for (const auto& item : array) {
    if (item.value("name", std::string()) == name) return &item;
  }
  return nullptr;
}

std::string system_ini(const std::string& system, const fs::path& events) {
  return "[system]\nname = " + system + "\nstop_timeout = 2s\n"
         "[number_source:src]\nout.out = numbers\nprocess = prod\nrestart = always\nrestart_backoff = 10ms\n"
         "[number_sink:sink]\nin.in = numbers\nevent_file = " + compage_test::quoted(events) + "\n"
         "[adder_server:adder]\nin.service = sums\n"
         "[adder_client:client]\nout.service = sums\nrate_hz = 100\n";
}

TEST(Status, JsonDescribesTheRunningSystem) {
  TempDir dir;
  const std::string system = unique("status");
  const auto events = dir / "events";
  const auto ini = dir.write("status.ini", system_ini(system, events));
  const auto log = dir / "run.log";
  const pid_t launcher = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  ASSERT_GT(launcher, 0);
  ASSERT_TRUE(compage_test::eventually([&] { return compage_test::events_named(events, "got").size() > 200; }))
      << compage_test::read_file(log);

  const auto status = run_cli({"status", ini.string(), "--json", "-P", plugins}, dir / "status.json");
  ASSERT_EQ(status.code, 0) << status.text;
  const auto doc = json::parse(status.text, nullptr, false);
  ASSERT_FALSE(doc.is_discarded()) << status.text;
  EXPECT_EQ(doc["system"], system);
  ASSERT_EQ(doc["processes"].size(), 2U) << status.text;
  for (const auto& p : doc["processes"]) EXPECT_TRUE(p["reachable"].get<bool>()) << p.dump();
  EXPECT_EQ(doc["processes"][0]["pid"], launcher);
  ASSERT_EQ(doc["instances"].size(), 4U);
  for (const auto& i : doc["instances"]) EXPECT_EQ(i["state"], "running") << i.dump();
  const json* src = named(doc["instances"], "src");
  ASSERT_NE(src, nullptr);
  EXPECT_EQ((*src)["process"], "prod");
  EXPECT_NE((*src)["pid"], launcher);
  EXPECT_EQ((*src)["restarts"], 0);
  EXPECT_THAT((*src)["loop"]["rate_hz"].get<double>(),
              testing::AllOf(testing::Gt(0.0),
                             testing::Le(250.0)));  // 200 Hz at most (absolute deadlines), less under load
  ASSERT_EQ((*src)["ports"].size(), 1U);
  EXPECT_EQ((*src)["ports"][0]["topic"], "numbers");
  EXPECT_EQ((*src)["ports"][0]["transport"], "shm");
  EXPECT_GT((*src)["ports"][0]["messages"].get<std::uint64_t>(), 100U);
  const json* sink = named(doc["instances"], "sink");
  ASSERT_NE(sink, nullptr);
  EXPECT_EQ((*sink)["pid"], launcher);
  EXPECT_GT((*sink)["ports"][0]["messages"].get<std::uint64_t>(), 100U);
  EXPECT_GT((*sink)["ports"][0]["latency_count"].get<std::uint64_t>(), 100U);
  EXPECT_GT((*sink)["ports"][0]["latency_p99_us"].get<double>(), 0.0);
  const json* numbers = named(doc["topics"], "numbers");
  ASSERT_NE(numbers, nullptr);
  EXPECT_EQ((*numbers)["pattern"], "PUB-SUB");
  EXPECT_GT((*numbers)["messages"].get<std::uint64_t>(), 100U);
  EXPECT_GE((*numbers)["latency_p99_us"].get<double>(), (*numbers)["latency_p50_us"].get<double>());
  const json* sums = named(doc["topics"], "sums");
  ASSERT_NE(sums, nullptr);
  EXPECT_EQ((*sums)["pattern"], "REQ-REP");
  EXPECT_EQ((*sums)["transport"], "inproc");

  // Rates need a window of a second; the human view names every instance.
  std::this_thread::sleep_for(1200ms);
  const auto again = run_cli({"status", ini.string(), "--json", "-P", plugins}, dir / "again.json");
  const auto doc2 = json::parse(again.text, nullptr, false);
  ASSERT_FALSE(doc2.is_discarded()) << again.text;
  EXPECT_THAT((*named(doc2["topics"], "numbers"))["messages_per_s"].get<double>(),
              testing::AllOf(testing::Gt(0.0), testing::Le(250.0)))
      << again.text;
  const auto table = run_cli({"status", ini.string(), "-P", plugins}, dir / "table.txt");
  EXPECT_EQ(table.code, 0);
  for (const std::string word : {"src", "sink", "adder", "client", "prod", "numbers", "PUB-SUB", "REQ-REP"}) {
    EXPECT_THAT(table.text, HasSubstr(word));
  }

  // kill -9 of the group: the launcher restarts it and status counts it.
  const pid_t prod = (*src)["pid"].get<pid_t>();
  ASSERT_EQ(kill(prod, SIGKILL), 0);
  json doc3;
  EXPECT_TRUE(compage_test::eventually([&] {
    const auto now = run_cli({"status", ini.string(), "--json", "-P", plugins}, dir / "restart.json");
    doc3 = json::parse(now.text, nullptr, false);
    if (doc3.is_discarded()) return false;
    const json* s = named(doc3["instances"], "src");
    return s != nullptr && (*s)["restarts"] == 1 && (*s)["state"] == "running" && (*s)["pid"] != prod;
  })) << doc3.dump(2);

  ASSERT_EQ(kill(launcher, SIGTERM), 0);
  EXPECT_EQ(wait_exit(launcher, 30s), 0) << compage_test::read_file(log);
}

TEST(Status, WatchRefreshesUntilInterruptedAndTheControlSegmentIsOwnerOnly) {
  TempDir dir;
  const std::string system = unique("status-watch");
  const auto ini = dir.write("watch.ini", system_ini(system, dir / "events"));
  const auto log = dir / "run.log";
  const pid_t launcher = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  ASSERT_GT(launcher, 0);
  // Only the same user may ask: the control topics are shm segments created 0600.
  // The control segments of the launcher and of process group prod.
  const std::vector<fs::path> control{
      icom::shm_segment_path(system, compage::runtime::control_topic("", "", launcher)),
      icom::shm_segment_path(system, compage::runtime::control_topic("", "prod", launcher))};
  ASSERT_TRUE(compage_test::eventually([&] {
    return std::all_of(control.begin(), control.end(), [](const fs::path& p) { return fs::exists(p); });
  })) << compage_test::read_file(log);
  for (const auto& path : control) {
    EXPECT_EQ(fs::status(path).permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write) << path;
  }
  const auto watch_log = dir / "watch.txt";
  const pid_t watch = spawn({COMPAGE_TEST_CLI, "status", ini.string(), "--watch", "0.2", "-P", plugins}, watch_log);
  ASSERT_GT(watch, 0);
  const auto screens = [&] {
    const auto text = compage_test::read_file(watch_log);
    std::size_t n = 0;
    for (auto at = text.find("system " + system); at != std::string::npos; at = text.find("system " + system, at + 1)) ++n;
    return n;
  };
  EXPECT_TRUE(compage_test::eventually([&] { return screens() >= 3; })) << compage_test::read_file(watch_log);
  ASSERT_EQ(kill(watch, SIGINT), 0);
  EXPECT_EQ(wait_exit(watch, 10s), 0) << "Ctrl-C ends --watch cleanly";
  ASSERT_EQ(kill(launcher, SIGTERM), 0);
  EXPECT_EQ(wait_exit(launcher, 30s), 0) << compage_test::read_file(log);
  for (const auto& path : control) EXPECT_FALSE(fs::exists(path)) << "left behind: " << path;
}

TEST(Status, MalformedRequestsGetErrorReplies) {
  TempDir dir;
  const std::string system = unique("status-bad");
  const auto ini = dir.write("bad.ini", system_ini(system, dir / "events"));
  const auto log = dir / "run.log";
  const pid_t launcher = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  ASSERT_GT(launcher, 0);
  auto& registry = compage::ComponentRegistry::global();
  registry.load(COMPAGE_TEST_PORTS_PLUGIN);
  const auto config = compage::load_system_config(ini, registry);
  icom::Domain domain(compage::icom_domain_name(system));
  auto requester = domain.requester<compage::runtime::ControlRequest, compage::runtime::ControlReply>(
      compage::runtime::control_options(config, compage::runtime::control_topic("", "", launcher)));
  const auto ask = [&](compage::runtime::ControlRequest request) {
    std::string text;
    EXPECT_TRUE(compage_test::eventually([&] {
      auto reply = requester.request(request, 500ms);
      if (!reply) return false;
      text = (*reply)->code == 0 ? std::string("ok") : std::string((*reply)->text, (*reply)->size);
      return true;
    })) << compage_test::read_file(log);
    return text;
  };
  compage::runtime::ControlRequest good;
  EXPECT_EQ(ask(good), "ok");
  auto bad = good;
  bad.magic = 0xdeadbeef;
  EXPECT_THAT(ask(bad), HasSubstr("not a compage control request"));
  bad = good;
  bad.version = 99;
  EXPECT_THAT(ask(bad), HasSubstr("control protocol version 99 is not spoken here"));
  bad = good;
  bad.command = 7;
  EXPECT_THAT(ask(bad), HasSubstr("unknown control command 7"));
  bad = good;
  bad.page = 1000;
  bad.token = 42;
  EXPECT_THAT(ask(bad), HasSubstr("page 1000 of a 1-page document does not exist"));
  EXPECT_EQ(ask(good), "ok") << "still serving";
  ASSERT_EQ(kill(launcher, SIGTERM), 0);
  EXPECT_EQ(wait_exit(launcher, 30s), 0) << compage_test::read_file(log);
}

// The split demo: two runs of one system that join on purpose ([system] join = true in both
// files). Each run's control topics carry its launcher's pid: status of a file asks the run
// of that file's instances, every time; a topic whose writer is in the other run shows the
// rate its readers see.
TEST(Status, TwoRunsThatJoinAnswerEachForItself) {
  TempDir dir;
  const std::string system = unique("status-split");
  const std::string name = "system.name=" + system;
  const std::string producer_ini = COMPAGE_TEST_SOURCE_DIR "/configs/demo-producer.ini";
  const std::string consumer_ini = COMPAGE_TEST_SOURCE_DIR "/configs/demo-consumer.ini";
  const pid_t producer =
      spawn({COMPAGE_TEST_CLI, "run", producer_ini, "--set", name, "--set", "gen.rate_hz=100"},
            dir / "producer.log");
  const pid_t consumer = spawn(
      {COMPAGE_TEST_CLI, "run", consumer_ini, "--set", name, "--set", "out.expect=0"}, dir / "consumer.log");
  ASSERT_GT(producer, 0);
  ASSERT_GT(consumer, 0);
  const auto logs = [&] {
    return compage_test::read_file(dir / "producer.log") + compage_test::read_file(dir / "consumer.log");
  };
  json doc;
  const auto status_of = [&](const std::string& ini, const std::string& file) {
    const auto out = run_cli({"status", ini, "--json", "--set", name}, dir / file);
    doc = json::parse(out.text, nullptr, false);
    return out.code == 0 && !doc.is_discarded();
  };
  ASSERT_TRUE(compage_test::eventually([&] {
    if (!status_of(consumer_ini, "wait.json")) return false;
    const json* out = named(doc["instances"], "out");
    return out != nullptr && (*out)["ports"].size() == 1 && (*out)["ports"][0].value("messages", 0) > 50;
  })) << doc.dump(2)
      << logs();
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(status_of(consumer_ini, "consumer.json")) << logs();
    ASSERT_EQ(doc["processes"].size(), 1U) << doc.dump(2);
    EXPECT_EQ(doc["processes"][0]["pid"], consumer) << "call " << i << ": " << doc.dump(2);
    for (const auto& instance : doc["instances"]) EXPECT_EQ(instance["pid"], consumer) << instance.dump();
    ASSERT_TRUE(status_of(producer_ini, "producer.json")) << logs();
    ASSERT_EQ(doc["processes"].size(), 1U) << doc.dump(2);
    EXPECT_EQ((*named(doc["instances"], "gen"))["pid"], producer) << "call " << i << ": " << doc.dump(2);
  }
  // demo/raw's writer is in the other run: its readers' rate stands in.
  std::this_thread::sleep_for(1200ms);
  ASSERT_TRUE(status_of(consumer_ini, "rates.json")) << logs();
  const json* raw = named(doc["topics"], "demo/raw");
  ASSERT_NE(raw, nullptr);
  EXPECT_GT((*raw)["messages"].get<std::uint64_t>(), 50U) << doc.dump(2);
  EXPECT_NEAR((*raw)["messages_per_s"].get<double>(), 100.0, 50.0) << doc.dump(2);

  // A third run that does not join is refused, naming both launchers.
  const auto third =
      run_cli({"run", consumer_ini, "--set", name, "--set", "system.join=false"}, dir / "third.log");
  EXPECT_EQ(third.code, 2) << third.text;
  EXPECT_THAT(third.text,
              HasSubstr("system '" + system + "' is already running on this host (launcher pids "));
  EXPECT_THAT(third.text, HasSubstr(std::to_string(producer)));
  EXPECT_THAT(third.text, HasSubstr(std::to_string(consumer)));

  ASSERT_EQ(kill(consumer, SIGTERM), 0);
  EXPECT_EQ(wait_exit(consumer, 30s), 0) << logs();
  ASSERT_EQ(kill(producer, SIGTERM), 0);
  EXPECT_EQ(wait_exit(producer, 30s), 0) << logs();
  EXPECT_THAT(icom::shm_segments(system), testing::IsEmpty()) << "left behind";
}

TEST(Status, ASystemThatIsNotRunning) {
  TempDir dir;
  const std::string system = unique("status-none");
  const auto ini = dir.write("none.ini", system_ini(system, dir / "events"));
  const auto out = run_cli({"status", ini.string(), "--timeout", "200ms", "-P", plugins}, dir / "status.txt");
  EXPECT_EQ(out.code, 1) << out.text;
  EXPECT_THAT(out.text,
              HasSubstr("not reachable: not running: no launcher of system '" + system + "' on this host"));
  EXPECT_THAT(out.text, HasSubstr("system '" + system + "' is not running"));
  EXPECT_THAT(icom::shm_segments(system), testing::IsEmpty());
  const auto bad = run_cli({"status", ini.string(), "--timeout", "soon", "-P", plugins}, dir / "bad.txt");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.text, HasSubstr("--timeout soon"));
}

}  // namespace
