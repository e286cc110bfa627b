// A program that embeds compage (compage/examples/embed.cpp) runs a system of the demo
// components through compage/runner.hpp, for real: a process group that is the program
// itself started again (`compage-embed run-group ...`), shm between the processes, the stop
// a component asks for, nothing left behind.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "compage/system.hpp"
#include "icom/shm_names.hpp"
#include "test_support.hpp"

namespace {

using compage_test::TempDir;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

TEST(Embedding, AProgramOfItsOwnRunsASystemWithAProcessGroupThroughTheRunner) {
  TempDir dir;
  const std::string system = compage_test::unique("embed");
  const auto ini =
      dir.write("embed.ini", "[system]\nname = " + system +
                                 "\nstop_timeout = 2s\n"
                                 "[generator:gen]\nrate_hz = 200\ncount = 40\nout.values = raw\n"
                                 "process = source\n"
                                 "[relay:double]\ngain = 2\nin.input = raw\nout.output = doubled\n"
                                 "[sink:out]\nexpect = 40\nprint = false\nin.input = doubled\n"
                                 "[topic:raw]\npolicy = block\n[topic:doubled]\npolicy = block\n");
  const auto log = dir / "embed.log";
  const pid_t pid = compage_test::spawn({COMPAGE_TEST_EMBED, ini.string()}, log);
  ASSERT_GT(pid, 0);
  EXPECT_EQ(compage_test::wait_exit(pid, 60s), 0) << compage_test::read_file(log);
  const auto text = compage_test::read_file(log);
  EXPECT_THAT(text, HasSubstr("embed: running system '" + system + "': 3 instances, 1 process groups"));
  EXPECT_THAT(text, HasSubstr("process group 'source' started (pid"));
  EXPECT_THAT(text, HasSubstr("[source/gen]")) << "the group ran in the program's own run-group";
  EXPECT_THAT(text, HasSubstr("received the 40 readings expected: stopping the system"));
  EXPECT_THAT(text, HasSubstr("embed: system '" + system + "' ended with status 0"));
  EXPECT_TRUE(compage_test::eventually(
      [&] { return icom::shm_segments(compage::icom_domain_name(system)).empty(); }, 5s))
      << testing::PrintToString(icom::shm_segments(compage::icom_domain_name(system)));
}

TEST(Embedding, BadInputIsAnErrorOfTheProgram) {
  TempDir dir;
  const auto ini = dir.write(
      "bad.ini", "[system]\nname = " + compage_test::unique("embed-bad") + "\n[no_such_component:x]\n");
  const auto log = dir / "bad.log";
  const pid_t pid = compage_test::spawn({COMPAGE_TEST_EMBED, ini.string()}, log);
  ASSERT_GT(pid, 0);
  EXPECT_EQ(compage_test::wait_exit(pid, 30s), 2);
  EXPECT_THAT(compage_test::read_file(log),
              HasSubstr("embed: error: " + ini.string() + ":3: [no_such_component:x] unknown component"));
}

}  // namespace
