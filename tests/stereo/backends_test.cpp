#include "stereo/matcher.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <unistd.h>

#include "stereo/evaluation.hpp"
#include "stereo/image_io.hpp"
#include "stereo/synthetic_scene.hpp"

namespace stereo {
namespace {

TEST(Backends, AreSelectedByNameAndAllFindTheSyntheticScene) {
  const SyntheticScene scene = make_random_dot_scene({{320, 240}, 8, {}, 2});
  MatcherParameters p;
  p.num_disparities = 64;
  p.threads = 2;
  for (const std::string& name : matcher_names()) {
    auto m = make_matcher(name, p);
    EXPECT_EQ(m->name(), name);
    cv::Mat disp;
    m->compute(scene.left, scene.right, disp);
    ASSERT_EQ(disp.type(), CV_16UC1);
    const Evaluation e = evaluate(disp, scene.disparity);
    EXPECT_GT(e.density, 0.6) << name;
    EXPECT_LT(e.bad2, 0.05) << name;
  }
}

TEST(Backends, UnknownNamesAndBadParametersAreErrors) {
  EXPECT_THROW(make_matcher("opencv-xyz"), Error);
  MatcherParameters p;
  p.num_disparities = 40;
  for (const std::string& name : matcher_names()) EXPECT_THROW(make_matcher(name, p), Error) << name;
  p.num_disparities = 64;
  auto bm = make_matcher("opencv-bm", p);
  cv::Mat out;
  EXPECT_THROW(bm->compute(cv::Mat(50, 60, CV_8UC1), cv::Mat(50, 60, CV_8UC1), out), Error);  // 64 > width
  EXPECT_THROW(bm->compute(cv::Mat(50, 100, CV_8UC1), cv::Mat(51, 100, CV_8UC1), out), Error);
}

TEST(ImageIo, UnreadableImagesNameTheFile) {
  try {
    read_image("/nonexistent/left.png");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/left.png"), std::string::npos);
  }
  const auto bad = std::filesystem::temp_directory_path() / ("stereo_not_an_image_" + std::to_string(::getpid()) + ".png");
  { std::ofstream(bad) << "not a png"; }
  try {
    read_image(bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos);
  }
  std::filesystem::remove(bad);
}

}  // namespace
}  // namespace stereo
