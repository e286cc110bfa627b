// compage::run in the calling process (compage/runner.hpp), as a program embedding compage
// uses it: RunOptions::stop ends a run from another thread; what cannot run is an Error.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

#include "compage/error.hpp"
#include "compage/runner.hpp"
#include "compage/system.hpp"
#include "icom/shm_names.hpp"
#include "test_support.hpp"

namespace {

using compage_test::TempDir;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

// The demo plugin, where the compage program finds it (<exe>/../lib/compage).
const auto demo_plugins =
    compage_test::fs::path(COMPAGE_TEST_CLI).parent_path().parent_path() / "lib" / "compage";

std::string demo_system(const std::string& name) {
  return "[system]\nname = " + name +
         "\n[generator:gen]\nrate_hz = 100\nout.values = raw\n"
         "[sink:out]\nprint = false\nin.input = raw\n";
}

TEST(Runner, AStopRequestedFromAnotherThreadEndsTheRunCleanly) {
  TempDir dir;
  const std::string system = compage_test::unique("runner-stop");
  compage::RunOptions options;
  options.file = dir.write("stop.ini", demo_system(system));
  options.plugin_paths = {demo_plugins};
  const auto config = compage::load_system(options);
  std::stop_source stop;
  options.stop = stop.get_token();
  std::jthread stopper([&] {
    std::this_thread::sleep_for(300ms);
    stop.request_stop();
  });
  const auto started = std::chrono::steady_clock::now();
  EXPECT_EQ(compage::run(config, options), 0);
  EXPECT_GE(std::chrono::steady_clock::now() - started, 250ms) << "it ran until the stop";
  EXPECT_THAT(icom::shm_segments(system), testing::IsEmpty()) << "no segment and no run lock left";
}

TEST(Runner, WhatCannotRunIsAnErrorNamingTheFile) {
  TempDir dir;
  compage::RunOptions options;
  options.file =
      dir.write("hosts.ini", "[system]\nname = " + compage_test::unique("runner-hosts") +
                                 "\n[host:robot]\naddress = 127.0.0.1\n[host:base]\naddress = 127.0.0.2\n"
                                 "[generator:gen]\nout.values = raw\n"
                                 "[sink:out]\nhost = base\nin.input = raw\n");
  options.plugin_paths = {demo_plugins};
  const auto config = compage::load_system(options);
  EXPECT_THAT(compage_test::error_message([&] { (void)compage::run(config, options); }),
              HasSubstr(options.file.string() + ": system '" + config.name +
                        "' runs on 2 hosts (robot, base): start each part with `compage run"));
}

}  // namespace
