// The [dds] section and placement keys (process, process_per_replica, host, restart...):
// parsing, `auto` resolved from the placement of a topic's endpoints, and every impossible
// placement refused with file:line naming the instances.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "compage/config.hpp"
#include "test_support.hpp"

namespace {

using compage_test::error_message;
using ::testing::HasSubstr;
using ::testing::Not;

compage::ComponentRegistry& registry() {
  auto& r = compage::ComponentRegistry::global();
  r.load(COMPAGE_TEST_PORTS_PLUGIN);
  return r;
}

compage::SystemConfig parse(const std::string& text, std::vector<std::string> overrides = {}) {
  compage::ConfigOptions options;
  options.overrides = std::move(overrides);
  return compage::parse_system_config(text, "place.ini", registry(), options);
}

std::string parse_error(const std::string& text) {
  return error_message([&] { (void)parse(text); });
}

const std::string pair = "[number_source:src]\nout.out = numbers\n[number_sink:sink]\nin.in = numbers\n";

TEST(DdsSection, KeysReachDdsSettings) {
  const auto config = parse("[dds]\ndomain_id = 7\ninterfaces = lo\npeers = 127.0.0.1, 127.0.0.2\n"
                            "multicast = false\nmatch_grace = 50ms\n" + pair);
  EXPECT_EQ(config.dds.domain_id, 7);
  EXPECT_EQ(config.dds.interfaces, std::vector<std::string>{"lo"});
  EXPECT_EQ(config.dds.peers, (std::vector<std::string>{"127.0.0.1", "127.0.0.2"}));
  EXPECT_EQ(config.dds.match_grace, std::chrono::milliseconds(50));
}

TEST(DdsSection, OverridesFromTheCommandLine) {
  const auto config = parse(pair, {"dds.domain_id=12"});
  EXPECT_EQ(config.dds.domain_id, 12);
}

TEST(DdsSection, UnknownKeySuggests) {
  const auto message = parse_error("[dds]\ndomian_id = 3\n" + pair);
  EXPECT_THAT(message, HasSubstr("place.ini:2: [dds] unknown key 'domian_id' (did you mean 'domain_id'?)"));
}

TEST(DdsSection, BadValueNamesTheKey) {
  const auto message = parse_error("[system]\n[dds]\ndomain_id = lots\n" + pair);
  EXPECT_THAT(message, HasSubstr("place.ini:3: [dds] domain_id:"));
}

// One grammar of durations for the whole file: icom's keys take compage's units too.
TEST(TopicSection, DurationsTakeTheUnitsOfEveryDuration) {
  const auto config = parse(pair + "[topic:numbers]\nblock_timeout = 1min\ndeadline = 1.5h\n");
  EXPECT_EQ(config.topic("numbers")->options.block_timeout, std::chrono::seconds(60));
  EXPECT_EQ(config.topic("numbers")->options.deadline, std::chrono::seconds(5400));
  EXPECT_EQ(parse("[dds]\nmatch_grace = 2min\n" + pair).dds.match_grace, std::chrono::seconds(120));
  EXPECT_THAT(parse_error(pair + "[topic:numbers]\nblock_timeout = 5\n"),
              HasSubstr("place.ini:6: [topic:numbers] block_timeout: topic 'numbers', key 'block_timeout': "
                        "'5' has no unit (write e.g. 5ms or 5s; units: ns, us, ms, s, min, h)"));
  EXPECT_THAT(parse_error(pair + "[topic:numbers]\nblock_timeout = 5m\n"),
              HasSubstr("place.ini:6: [topic:numbers] block_timeout: topic 'numbers', key 'block_timeout': "
                        "'5m': unknown unit 'm'"));
}

// Integers are range-checked before they are narrowed: 4294967295 used to become -1, "unset",
// and the default domain was used without a word.
TEST(DdsSection, DomainIdOutOfRangeIsRefusedNotWrapped) {
  for (const char* id : {"4294967295", "2147483648", "233"}) {
    EXPECT_THAT(parse_error(std::string("[dds]\ndomain_id = ") + id + "\n" + pair),
                HasSubstr(std::string("place.ini:2: [dds] domain_id: dds key 'domain_id': dds: domain_id ") +
                          id + " is outside 0 ... 232"))
        << id;
  }
  EXPECT_THAT(
      parse_error("[dds]\ndomain_id = 4294967296\n" + pair),
      HasSubstr("place.ini:2: [dds] domain_id: dds key 'domain_id': domain_id '4294967296' is too large"));
  EXPECT_THAT(parse_error("[dds]\ndomain_id = -1\n" + pair), HasSubstr("place.ini:2: [dds] domain_id:"));
  EXPECT_EQ(parse("[dds]\ndomain_id = 232\n" + pair).dds.domain_id, 232);
  EXPECT_EQ(parse("[dds]\ndomain_id = 0\n" + pair).dds.domain_id, 0);
}

// A range error of a topic key names the key's line, not the [topic:] header.
TEST(TopicSection, RangeErrorsNameTheKeysLine) {
  const struct {
    const char* line;
    const char* what;
  } cases[] = {
      {"depth = 0", "depth 0 is outside 1 ... 1024"},
      {"depth = 5000", "depth 5000 is outside 1 ... 1024"},
      {"max_held = 0", "max_held 0 is outside 1 ... 1024"},
      {"max_endpoints = 1", "max_endpoints 1 is outside 2 ... 1024"},
      {"max_payload = 64GiB", "max_payload above 32 GiB"},
      {"depth = 4294967296", "depth '4294967296' is too large"},
  };
  for (const auto& c : cases) {
    const auto message = parse_error(pair + "[topic:numbers]\nexternal = false\n" + c.line + "\n");
    const std::string key(c.line, std::string_view(c.line).find(' '));
    EXPECT_THAT(message, HasSubstr("place.ini:7: [topic:numbers] " + key + ": topic 'numbers'")) << c.line;
    EXPECT_THAT(message, HasSubstr(c.what)) << c.line;
    EXPECT_THAT(message, Not(HasSubstr("place.ini:5"))) << message;  // the header, once
  }
  // Both keys are reported, each at its line, and a good key after a bad one is kept.
  const auto both = parse_error(pair + "[topic:numbers]\ndepth = 0\nmax_held = 2000\n");
  EXPECT_THAT(both, HasSubstr("place.ini:6: [topic:numbers] depth:"));
  EXPECT_THAT(both, HasSubstr("place.ini:7: [topic:numbers] max_held:"));
  EXPECT_EQ(parse(pair + "[topic:numbers]\ndepth = 1024\nmax_held = 8\n").topic("numbers")->options.depth,
            1024U);
}

TEST(Placement, AutoIsInprocInOneProcessAndShmAcrossProcesses) {
  EXPECT_EQ(parse(pair).topic("numbers")->options.transport, icom::Transport::inproc);
  EXPECT_EQ(parse("[number_source:src]\nout.out = numbers\nprocess = a\n[number_sink:sink]\nin.in = numbers\nprocess = a\n")
                .topic("numbers")->options.transport,
            icom::Transport::inproc);
  const auto split = parse("[number_source:src]\nout.out = numbers\nprocess = a\n[number_sink:sink]\nin.in = numbers\n");
  EXPECT_EQ(split.topic("numbers")->options.transport, icom::Transport::shm);
  ASSERT_EQ(split.processes.size(), 1u);
  EXPECT_EQ(split.processes[0].name, "a");
  EXPECT_EQ(split.processes[0].instances, std::vector<std::string>{"src"});
  EXPECT_EQ(split.instances[1].process, "");
}

TEST(Placement, ReplicasOneProcessEachOrAllInOne) {
  const std::string base = "[number_pusher:src]\nout.out = work\n[number_puller:w]\nin.in = work\nreplicas = 3\nprocess = worker\n";
  const auto together = parse(base);
  ASSERT_EQ(together.processes.size(), 1u);
  EXPECT_EQ(together.processes[0].instances, (std::vector<std::string>{"w#0", "w#1", "w#2"}));
  const auto spread = parse(base + "process_per_replica = true\n");
  ASSERT_EQ(spread.processes.size(), 3u);
  EXPECT_EQ(spread.processes[2].name, "worker#2");
  EXPECT_EQ(spread.instances[3].process, "worker#2");
  EXPECT_EQ(spread.topic("work")->options.transport, icom::Transport::shm);
}

TEST(Placement, RestartSettingsFromInstanceOrProcessSection) {
  const auto config = parse("[number_source:src]\nout.out = numbers\nprocess = a\nrestart = on-failure\n"
                            "[number_sink:sink]\nin.in = numbers\nprocess = b\n"
                            "[process:b]\nrestart = always\nrestart_backoff = 50ms\nmax_restarts = 3\n");
  ASSERT_EQ(config.processes.size(), 2u);
  EXPECT_EQ(config.processes[0].restart, compage::RestartPolicy::on_failure);
  EXPECT_EQ(config.processes[0].max_restarts, 10);
  EXPECT_EQ(config.process("b")->restart, compage::RestartPolicy::always);
  EXPECT_EQ(config.process("b")->restart_backoff, std::chrono::milliseconds(50));
  EXPECT_EQ(config.process("b")->max_restarts, 3);
}

TEST(Placement, InprocAcrossProcessesNamesBothInstances) {
  const auto message = parse_error("[number_source:src]\nout.out = numbers\nprocess = a\n"
                                   "[number_sink:sink]\nin.in = numbers\nprocess = b\n"
                                   "[topic:numbers]\ntransport = inproc\n");
  EXPECT_THAT(message, HasSubstr("place.ini:8: [topic:numbers] transport = inproc cannot connect instance 'src'"));
  EXPECT_THAT(message, HasSubstr("process 'a'"));
  EXPECT_THAT(message, HasSubstr("instance 'sink' (subscriber 'in', in process 'b')"));
  EXPECT_THAT(message, HasSubstr("use shm or auto"));
}

TEST(Placement, InprocBetweenMainProcessAndAGroup) {
  const auto message = parse_error("[number_source:src]\nout.out = numbers\n"
                                   "[number_sink:sink]\nin.in = numbers\nprocess = b\n"
                                   "[topic:numbers]\ntransport = inproc\n");
  EXPECT_THAT(message, HasSubstr("in the main process"));
  EXPECT_THAT(message, HasSubstr("instance 'sink'"));
}

TEST(Placement, ImpossiblePlacements) {
  EXPECT_THAT(parse_error(pair + "host = robot\n"),
              HasSubstr("place.ini:5: [number_sink:sink] host = robot: no [host:robot] section; declare it with its "
                        "address"));
  EXPECT_THAT(parse_error(pair + "restart = always\n"),
              HasSubstr("place.ini:5: [number_sink:sink] restart needs process = NAME"));
  EXPECT_THAT(parse_error(pair + "replicas = 2\nprocess_per_replica = true\n"),
              HasSubstr("place.ini:6: [number_sink:sink] process_per_replica needs process = NAME"));
  EXPECT_THAT(parse_error(pair + "process = a/b\n"), HasSubstr("place.ini:5: [number_sink:sink] process: 'a/b' must be"));
  EXPECT_THAT(parse_error(pair + "process = worker\n[process:wroker]\nrestart = always\n"),
              HasSubstr("place.ini:6: [process:wroker] no instance has process = wroker (did you mean 'worker'?)"));
  EXPECT_THAT(parse_error(pair + "process = w\n[process:w]\nrestrat = always\n"),
              HasSubstr("place.ini:7: [process:w] unknown key 'restrat' (did you mean 'restart'?)"));
  EXPECT_THAT(parse_error(pair + "process = w\nrestart = sometimes\n"), HasSubstr("place.ini:6: [number_sink:sink] restart:"));
}

TEST(Placement, ConflictingRestartSettingsOfOneGroup) {
  const auto message = parse_error("[number_source:src]\nout.out = numbers\nprocess = a\nmax_restarts = 2\n"
                                   "[number_sink:sink]\nin.in = numbers\nprocess = a\nmax_restarts = 5\n");
  EXPECT_THAT(message, HasSubstr("place.ini:8: [number_sink:sink] max_restarts = 5 conflicts with max_restarts = 2"));
  EXPECT_THAT(message, HasSubstr("place.ini:4"));
}

TEST(Placement, DisabledInstancesPlaceNothing) {
  const auto config = parse(pair + "[number_sink:other]\nin.in = numbers\nprocess = b\nenabled = false\n");
  EXPECT_TRUE(config.processes.empty());
  EXPECT_EQ(config.topic("numbers")->options.transport, icom::Transport::inproc);
}

}  // namespace

namespace hosts {

// Two hosts: the source on `robot`, a local sink there and a viewer on `base`.
const std::string two_hosts = "[host:robot]\naddress = 10.0.0.1\n"
                              "[host:base]\naddress = 10.0.0.2\ninterfaces = eth1\n"
                              "[number_source:src]\nout.out = numbers\n"
                              "[number_sink:local]\nin.in = numbers\nprocess = logger\n"
                              "[number_sink:viewer]\nin.in = numbers\nhost = base\n";

compage::SystemConfig parse_for(const std::string& text, const std::string& host) {
  compage::ConfigOptions options;
  options.host = host;
  return compage::parse_system_config(text, "place.ini", registry(), options);
}

TEST(Hosts, InstancesWithoutHostRunOnTheFirstHost) {
  const auto config = parse(two_hosts);
  ASSERT_EQ(config.hosts.size(), 2U);
  EXPECT_EQ(config.host, "robot");
  for (const auto& i : config.instances) EXPECT_EQ(i.host, i.name == "viewer" ? "base" : "robot") << i.name;
  ASSERT_EQ(config.processes.size(), 1U);
  EXPECT_EQ(config.processes[0].host, "robot");
}

TEST(Hosts, AutoBridgesTheWritersHostToDds) {
  const auto config = parse_for(two_hosts, "robot");
  const auto* topic = config.topic("numbers");
  ASSERT_NE(topic, nullptr);
  EXPECT_TRUE(topic->bridge_dds);
  EXPECT_EQ(topic->host_transports.at("robot"), icom::Transport::shm);  // two processes on robot
  EXPECT_EQ(topic->host_transports.at("base"), icom::Transport::dds);
  EXPECT_EQ(topic->options.transport, icom::Transport::shm);
  EXPECT_EQ(parse_for(two_hosts, "base").topic("numbers")->options.transport, icom::Transport::dds);
}

TEST(Hosts, AutoIsDdsWhenNoReaderSharesTheWritersHost) {
  const auto config = parse_for("[host:a]\naddress = 10.0.0.1\n[host:b]\naddress = 10.0.0.2\n"
                                "[number_source:src]\nout.out = numbers\n"
                                "[number_sink:sink]\nin.in = numbers\nhost = b\n",
                                "a");
  const auto* topic = config.topic("numbers");
  EXPECT_FALSE(topic->bridge_dds);
  EXPECT_EQ(topic->options.transport, icom::Transport::dds);
  EXPECT_EQ(topic->host_transports.at("b"), icom::Transport::dds);
}

TEST(Hosts, PushPullAcrossHostsIsDdsEverywhere) {
  const auto config = parse_for("[host:a]\naddress = 10.0.0.1\n[host:b]\naddress = 10.0.0.2\n"
                                "[number_pusher:src]\nout.out = jobs\n"
                                "[number_puller:w]\nin.in = jobs\nreplicas = 2\n"
                                "[number_puller:far]\nin.in = jobs\nhost = b\n",
                                "a");
  const auto* topic = config.topic("jobs");
  ASSERT_NE(topic, nullptr);
  EXPECT_FALSE(topic->bridge_dds);
  EXPECT_EQ(topic->options.transport, icom::Transport::dds);
}

TEST(Hosts, DdsSettingsOfTheSelectedHost) {
  const auto robot = parse_for(two_hosts, "robot");
  EXPECT_EQ(robot.dds.interfaces, std::vector<std::string>{"10.0.0.1"});
  EXPECT_EQ(robot.dds.peers, (std::vector<std::string>{"10.0.0.1", "10.0.0.2"}));
  const auto base = parse_for(two_hosts, "base");
  EXPECT_EQ(base.host, "base");
  EXPECT_EQ(base.dds.interfaces, std::vector<std::string>{"eth1"});
}

TEST(Hosts, PartOnHostKeepsItsInstancesAndGroups) {
  const auto robot = compage::part_on_host(parse_for(two_hosts, "robot"));
  ASSERT_EQ(robot.instances.size(), 2U);
  EXPECT_EQ(robot.processes.size(), 1U);
  const auto base = compage::part_on_host(parse_for(two_hosts, "base"));
  ASSERT_EQ(base.instances.size(), 1U);
  EXPECT_EQ(base.instances[0].name, "viewer");
  EXPECT_TRUE(base.processes.empty());
}

TEST(Hosts, ImpossibleHostPlacements) {
  const auto shm = error_message([&] { (void)parse(two_hosts + "[topic:numbers]\ntransport = shm\n"); });
  EXPECT_THAT(shm, HasSubstr("place.ini:15: [topic:numbers] transport = shm cannot connect instance 'src'"));
  EXPECT_THAT(shm, HasSubstr("on host 'base'"));
  EXPECT_THAT(shm, HasSubstr("they run on different hosts; use dds or auto"));
  EXPECT_THAT(parse_error("[host:a]\naddress = 10.0.0.1\n[host:b]\n" + pair),
              HasSubstr("place.ini:3: [host:b] needs address = IP"));
  EXPECT_THAT(parse_error("[host:a]\naddress = 10.0.0.1\n[host:b]\naddress = 10.0.0.1\n" + pair),
              HasSubstr("place.ini:4: [host:b] address 10.0.0.1 is also the address of host 'a'"));
  EXPECT_THAT(parse_error("[host:robot]\naddress = 10.0.0.1\n[host:base]\naddress = 10.0.0.2\n" + pair + "host = bsae\n"),
              HasSubstr("place.ini:9: [number_sink:sink] host = bsae: no [host:bsae] section (did you mean 'base'?); "
                        "the hosts: robot, base"));
  EXPECT_THAT(parse_error("[host:a]\naddress = 10.0.0.1\nadress = 1\n" + pair),
              HasSubstr("place.ini:3: [host:a] unknown key 'adress' (did you mean 'address'?)"));
  EXPECT_THAT(parse_error("[host:a]\naddress = 10.0.0.1\n[host:a]\naddress = 10.0.0.3\n" + pair),
              HasSubstr("place.ini:3: section [host:a] appears twice (first at line 1)"));
  const auto split = parse_error("[host:a]\naddress = 10.0.0.1\n[host:b]\naddress = 10.0.0.2\n"
                                 "[number_source:src]\nout.out = numbers\nprocess = p\n"
                                 "[number_sink:sink]\nin.in = numbers\nprocess = p\nhost = b\n");
  EXPECT_THAT(split, HasSubstr("place.ini:10: [number_sink:sink] process = p: process 'p' has instances on host 'a'"));
  EXPECT_THAT(error_message([&] { (void)parse_for(two_hosts, "bsae"); }),
              HasSubstr("--host bsae: place.ini has no [host:bsae] (did you mean 'base'?); its hosts: robot, base"));
  EXPECT_THAT(error_message([&] { (void)parse_for(pair, "a"); }), HasSubstr("--host a: place.ini declares no hosts"));
}

// An address that is not an IPv4 address is refused at its line; before, `validate` accepted
// it and `compage run` failed inside Cyclone DDS naming an instance's line.
TEST(Hosts, AnAddressMustBeAnIpv4Address) {
  for (const char* bad : {"not-an-ip", "10.77.0", "999.300.1.1", "10.0.0.1.5", "robot.local", "010.0.0.1"}) {
    const auto message = parse_error(std::string("[host:a]\naddress = ") + bad +
                                     "\n[host:b]\naddress = 10.0.0.2\n" + pair + "host = b\n");
    EXPECT_THAT(message,
                HasSubstr(std::string("place.ini:2: [host:a] address: '") + bad +
                          "' is not an IPv4 address (four numbers 0-255, e.g. 10.0.0.2; host names are not "
                          "accepted)"))
        << bad;
    EXPECT_THAT(message, Not(HasSubstr("needs address"))) << message;
  }
  EXPECT_THAT(parse_error("[host:a]\naddress = fe80::1\n" + pair),
              HasSubstr("place.ini:2: [host:a] address: 'fe80::1' is an IPv6 address"));
  EXPECT_THAT(parse_error("[host:a]\naddress = 10.0.0.1\ninterfaces = eth0, 10.0.0.256\n" + pair),
              HasSubstr("place.ini:3: [host:a] interfaces: '10.0.0.256' is not an IPv4 address"));
  EXPECT_THAT(
      parse_error("[host:a]\naddress = 10.0.0.1\ninterfaces = a/b\n" + pair),
      HasSubstr("place.ini:3: [host:a] interfaces: 'a/b' is not a network interface name (character '/')"));
  const auto good = parse("[host:a]\naddress = 192.168.1.20\ninterfaces = enp3s0, 192.168.1.20\n" + pair);
  EXPECT_EQ(good.hosts.at(0).address, "192.168.1.20");
  EXPECT_EQ(good.hosts.at(0).interfaces, (std::vector<std::string>{"enp3s0", "192.168.1.20"}));
}

// `compage run --host b` refuses a host with nothing to start; validation says so first.
TEST(Hosts, AHostWithoutEnabledInstancesIsRefused) {
  EXPECT_EQ(parse_error("[host:a]\naddress = 10.0.0.1\n[host:b]\naddress = 10.0.0.2\n" + pair),
            "place.ini:3: [host:b] no enabled instance runs on this host (`compage run --host b` would have "
            "nothing "
            "to start); place one with host = b or remove the section");
  EXPECT_THAT(parse_error("[host:a]\naddress = 10.0.0.1\n[host:b]\naddress = 10.0.0.2\n" + pair +
                          "host = b\nenabled = false\n"),
              HasSubstr("place.ini:3: [host:b] no enabled instance runs on this host"));
}

}  // namespace hosts
