// The command line of a process group's process: what the launcher writes (to_argv) is what
// the child reads (parse), option for option; bad arguments are refused by name.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "compage/error.hpp"
#include "runtime/child_command.hpp"

namespace {

using compage::runtime::ChildCommand;
using ::testing::HasSubstr;

std::string error_of(const std::vector<std::string>& arguments) {
  try {
    (void)ChildCommand::parse(arguments);
  } catch (const compage::Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(ChildCommand, WhatTheLauncherWritesTheChildReads) {
  ChildCommand command;
  command.executable = "/opt/compage/bin/compage";
  command.file = "/tmp/system with spaces.ini";
  command.group = "robot";
  command.parent_pid = 4242;
  command.host = "base";
  const auto temp = std::filesystem::temp_directory_path().string();
  command.plugin_paths = {temp, "/"};
  command.overrides = {"system.log_level=debug", "cam.rate_hz=10", "system.duration=0s"};
  command.crash_fd = 7;

  const auto argv = command.to_argv();
  ASSERT_GE(argv.size(), 3u);
  EXPECT_EQ(argv[0], command.executable);
  EXPECT_EQ(argv[1], "run-group");
  ChildCommand read = ChildCommand::parse({argv.begin() + 2, argv.end()});
  read.executable = command.executable;
  EXPECT_EQ(read, command);

  // Without the optional parts (no host, no crash pipe) too.
  command.host.clear();
  command.crash_fd = -1;
  command.plugin_paths.clear();
  const auto short_argv = command.to_argv();
  read = ChildCommand::parse({short_argv.begin() + 2, short_argv.end()});
  read.executable = command.executable;
  EXPECT_EQ(read, command);
}

TEST(ChildCommand, TheLongFormsAndOptionEqualsValueAreRead) {
  const auto read =
      ChildCommand::parse({"--group=g", "f.ini", "--set", "a.b=1", "-s", "c.d=2", "--parent-pid=9"});
  EXPECT_EQ(read.file, "f.ini");
  EXPECT_EQ(read.group, "g");
  EXPECT_EQ(read.parent_pid, 9);
  EXPECT_EQ(read.overrides, (std::vector<std::string>{"a.b=1", "c.d=2"}));
}

TEST(ChildCommand, BadArgumentsAreRefusedByName) {
  EXPECT_THAT(error_of({"f.ini"}), HasSubstr("--group is required"));
  EXPECT_THAT(error_of({"--group", "g"}), HasSubstr("the system's .ini file is required"));
  EXPECT_THAT(error_of({"f.ini", "--group"}), HasSubstr("--group needs a value"));
  EXPECT_THAT(error_of({"f.ini", "--group", "g", "--parent-pid", "12x"}),
              HasSubstr("--parent-pid needs an integer, not '12x'"));
  EXPECT_THAT(error_of({"f.ini", "--group", "g", "--bogus"}), HasSubstr("unexpected argument '--bogus'"));
  EXPECT_THAT(error_of({"f.ini", "g.ini", "--group", "g"}), HasSubstr("unexpected argument 'g.ini'"));
  EXPECT_THAT(error_of({"f.ini", "--group", "g", "-P", "/no/such/directory"}),
              HasSubstr("directory does not exist: /no/such/directory"));
}

}  // namespace
