// A system on two hosts, described by one .ini and started on each "machine" with
// `compage run FILE --host NAME`: the hosts are network namespaces joined by a veth pair that
// the test creates (root only), so Cyclone DDS between them uses real interfaces and static
// peers taken from the [host:NAME] sections. Numbers flow from robot to base over DDS and, on
// the same topic, to a reader in another process on robot over shm (the writer bridges);
// requests from robot are answered on base; base killed with kill -9 and started again
// resumes both while robot's own reader never stops.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "network_namespaces.hpp"
#include "test_support.hpp"

namespace {

using compage_test::spawn;
using compage_test::TempDir;
using compage_test::wait_exit;
using ::testing::HasSubstr;
using namespace std::chrono_literals;
namespace fs = compage_test::fs;

const std::string plugins = fs::path(COMPAGE_TEST_PORTS_PLUGIN).parent_path().string();

std::size_t count_of(const fs::path& file, const std::string& word) {
  return compage_test::events_named(file, word).size();
}

std::vector<std::string> with_prefix(std::vector<std::string> prefix, const std::vector<std::string>& args) {
  prefix.insert(prefix.end(), args.begin(), args.end());
  return prefix;
}

TEST(Hosts, TwoHostsFromOneIniOverVethWithRestart) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root for ip netns";
  test_support::NamespacePair hosts("cphost", 232);
  ASSERT_TRUE(hosts.ok()) << "could not create the namespaces and the veth pair";
  TempDir dir;
  const auto numbers = dir / "numbers";
  const auto near = dir / "near";  // a reader on the writer's host, in another process: shm
  const auto replies = dir / "replies";
  const std::string system = compage_test::unique("hosts");
  const auto ini = dir.write("two-hosts.ini",
                             "[system]\nname = " + system +
                                 "\nstop_timeout = 2s\n"
                                 "[dds]\ndomain_id = " +
                                 std::to_string(compage_test::dds_domain_id()) +
                                 "\nmatch_grace = 20ms\n"
                                 "[host:robot]\naddress = " +
                                 hosts.address(0) + "\ninterfaces = " + hosts.interface(0) +
                                 "\n"
                                 "[host:base]\naddress = " +
                                 hosts.address(1) +
                                 "\n"
                                 "[number_source:src]\nout.out = numbers\n"
                                 "[adder_client:client]\nout.service = sums\nrate_hz = 50\nevent_file = " +
                                 compage_test::quoted(replies) +
                                 "\n"
                                 "[number_sink:near]\nprocess = logger\nin.in = numbers\nevent_file = " +
                                 compage_test::quoted(near) +
                                 "\n"
                                 "[number_sink:far]\nhost = base\nin.in = numbers\nevent_file = " +
                                 compage_test::quoted(numbers) +
                                 "\n"
                                 "[adder_server:adder]\nhost = base\nin.service = sums\n"
                                 "[topic:numbers]\nreliability = reliable\n");
  const std::vector<std::string> run_base{COMPAGE_TEST_CLI, "run", ini.string(), "--host", "base", "-P", plugins};
  const std::vector<std::string> run_robot{COMPAGE_TEST_CLI, "run", ini.string(), "--host", "robot", "-P", plugins};

  // Both parts resolve `auto` to DDS and take their interface and peers from the .ini.
  const auto validate_log = dir / "validate.log";
  const pid_t validate = spawn({COMPAGE_TEST_CLI, "validate", ini.string(), "--host", "base", "-P", plugins},
                               validate_log);
  ASSERT_EQ(wait_exit(validate, 30s), 0) << compage_test::read_file(validate_log);
  EXPECT_THAT(compage_test::read_file(validate_log), HasSubstr("dds on base, shm on robot (bridged to dds)"));
  EXPECT_THAT(compage_test::read_file(validate_log), HasSubstr("dds on base, dds on robot"));  // REQ-REP

  const auto base_log = dir / "base.log";
  const auto robot_log = dir / "robot.log";
  pid_t base = spawn(with_prefix(hosts.prefix(1), run_base), base_log);
  const pid_t robot = spawn(with_prefix(hosts.prefix(0), run_robot), robot_log);
  ASSERT_GT(base, 0);
  ASSERT_GT(robot, 0);
  const auto logs = [&] {
    return "robot:\n" + compage_test::read_file(robot_log) + "\nbase:\n" + compage_test::read_file(base_log);
  };
  ASSERT_TRUE(compage_test::eventually([&] { return count_of(numbers, "got") > 50; }, 30s))
      << "numbers crossed the veth pair\n" << logs();
  ASSERT_TRUE(compage_test::eventually([&] { return count_of(replies, "reply_ok") > 20; }, 30s))
      << "requests answered across the hosts\n" << logs();
  ASSERT_TRUE(compage_test::eventually([&] { return count_of(near, "got") > 50; }, 30s))
      << "the same topic, zero copy on robot\n" << logs();

  // `compage status` on robot sees both hosts: the control endpoints speak DDS here.
  const auto status_log = dir / "status.json";
  const pid_t status = spawn(with_prefix(hosts.prefix(0), {COMPAGE_TEST_CLI, "status", ini.string(), "--host", "robot",
                                                           "--json", "--timeout", "5s", "-P", plugins}),
                             status_log);
  ASSERT_EQ(wait_exit(status, 60s), 0) << compage_test::read_file(status_log) << logs();
  const auto doc = nlohmann::json::parse(compage_test::read_file(status_log), nullptr, false);
  ASSERT_FALSE(doc.is_discarded()) << compage_test::read_file(status_log);
  ASSERT_EQ(doc["processes"].size(), 3U);  // robot: main and logger; base: main
  for (const auto& p : doc["processes"]) EXPECT_TRUE(p["reachable"].get<bool>()) << p.dump();
  for (const auto& i : doc["instances"]) {
    EXPECT_EQ(i["state"], "running") << i.dump();
    EXPECT_EQ(i["host"], i["name"] == "far" || i["name"] == "adder" ? "base" : "robot") << i.dump();
  }

  // base dies with kill -9; robot keeps running (its requests time out meanwhile) and
  // resumes with the restarted base.
  ASSERT_EQ(kill(base, SIGKILL), 0);
  EXPECT_EQ(wait_exit(base, 10s), 128 + SIGKILL);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(waitpid(robot, nullptr, WNOHANG), 0) << "robot keeps running\n" << logs();
  const auto near_before = count_of(near, "got");
  EXPECT_TRUE(compage_test::eventually([&] { return count_of(near, "got") > near_before + 20; }, 10s))
      << "robot's own reader does not notice\n" << logs();
  const auto numbers_before = count_of(numbers, "got");
  const auto replies_before = count_of(replies, "reply_ok");
  base = spawn(with_prefix(hosts.prefix(1), run_base), base_log);
  ASSERT_GT(base, 0);
  EXPECT_TRUE(compage_test::eventually([&] { return count_of(numbers, "got") > numbers_before + 50; }, 30s))
      << "numbers resume\n" << logs();
  EXPECT_TRUE(compage_test::eventually([&] { return count_of(replies, "reply_ok") > replies_before + 20; }, 30s))
      << "replies resume\n" << logs();

  ASSERT_EQ(kill(robot, SIGTERM), 0);
  ASSERT_EQ(kill(base, SIGTERM), 0);
  EXPECT_EQ(wait_exit(robot, 30s), 0) << logs();
  EXPECT_EQ(wait_exit(base, 30s), 0) << logs();
}

TEST(Hosts, RunWithoutHostNamesTheHosts) {
  TempDir dir;
  const auto ini = dir.write("two.ini",
                             "[host:a]\naddress = 10.9.0.1\n[host:b]\naddress = 10.9.0.2\n"
                             "[number_source:src]\nout.out = numbers\n[number_sink:sink]\nin.in = numbers\nhost = b\n");
  const auto log = dir / "run.log";
  const pid_t pid = spawn({COMPAGE_TEST_CLI, "run", ini.string(), "-P", plugins}, log);
  EXPECT_EQ(wait_exit(pid, 30s), 2);
  EXPECT_THAT(compage_test::read_file(log), HasSubstr("runs on 2 hosts (a, b): start each part with `compage run"));
}

}  // namespace
