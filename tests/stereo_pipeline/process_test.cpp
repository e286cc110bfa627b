// The pipeline in two compage processes: acquisition in one, stereo + transfer in the
// other, the frames over shared memory (`external = true` topics), run with the real CLI.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "pipeline_support.hpp"

namespace {

using stereo_test::TempDir;
using testing::HasSubstr;

TEST(Processes, AcquisitionAndProcessingOverSharedMemory) {
  TempDir dir;
  // The system name is part of the shm segment names: unique per test run.
  const std::string system =
      "[system]\nname = " + test_support::unique_name("stereo-proc") + "\njoin = true\n";
  const std::string frames = "[topic:t/frames]\nexternal = true\npolicy = block\nmax_payload = 1MiB\nblock_timeout = 20s\n";
  dir.write("acquisition.ini", system +
                                   "[acquisition:cam]\nsource = synthetic\nwidth = 320\nheight = 240\nformat = gray\n"
                                   "max_disparity = 28\nrate_hz = 20\ncount = 4\nout.frames = t/frames\n" + frames);
  dir.write("processing.ini", stereo_test::with_dir(
                                  system +
                                      "[stereo:match]\nthreads = 1\nnum_disparities = 32\nin.frames = t/frames\n"
                                      "out.disparity = t/disparity\n"
                                      "[transfer:out]\noutput_dir = @DIR@/out\nwrite = kitti\nexpect = 4\n"
                                      "in.disparity = t/disparity\nout.results = t/results\n" + frames +
                                      "[topic:t/disparity]\npolicy = block\nmax_payload = 1MiB\nmax_held = 8\n"
                                      "[topic:t/results]\nmax_payload = 1MiB\n",
                                  dir.path()));
  const std::string cli = std::string("timeout 120 ") + COMPAGE_CLI + " run ";
  const std::string command = "cd " + stereo_test::quoted(dir.path()) + " && { " + cli +
                              "processing.ini > processing.log 2>&1 & p=$!; " + cli +
                              "acquisition.ini > acquisition.log 2>&1; a=$?; wait $p; echo \"rc $a $?\"; }";
  const auto [rc, out] = stereo_test::run(command);
  const std::string logs = "acquisition:\n" + stereo_test::run("cat " + (dir / "acquisition.log").string()).second +
                           "processing:\n" + stereo_test::run("cat " + (dir / "processing.log").string()).second;
  EXPECT_EQ(rc, 0);
  EXPECT_THAT(out, HasSubstr("rc 0 0")) << logs;
  EXPECT_THAT(logs, HasSubstr("4 frame(s) delivered in order"));
  const cv::Mat disparity = cv::imread((dir / "out/disparity_000004.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(disparity.type(), CV_16UC1) << logs;
  EXPECT_EQ(disparity.size(), cv::Size(320, 240));
}

}  // namespace
