#include "stereo/demosaic.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "test_images.hpp"

namespace stereo {
namespace {

constexpr BayerPattern kPatterns[] = {BayerPattern::rggb, BayerPattern::bggr, BayerPattern::grbg, BayerPattern::gbrg};

// Tolerance against OpenCV: +-1 gray level in the interior (OpenCV's SIMD code rounds some
// means differently); the 1-pixel border is not compared, OpenCV copies its neighbour there
// while we mirror.
constexpr double kTolerance = 1.0;

TEST(Demosaic, OpenCvCodeOfEachPatternDecodesAFlatColour) {
  const cv::Mat flat(16, 16, CV_8UC3, cv::Scalar(30, 120, 210));  // B, G, R
  for (BayerPattern p : kPatterns) {
    const cv::Mat bayer = mosaic_bayer(flat, p);
    cv::Mat ours, theirs;
    cv::cvtColor(bayer, theirs, opencv_bayer_to_bgr_code(p));
    demosaic_bilinear(bayer, p, ours);
    const cv::Rect inner(1, 1, 14, 14);
    EXPECT_EQ(cv::norm(theirs(inner), flat(inner), cv::NORM_INF), 0.0) << to_string(p);
    EXPECT_EQ(cv::norm(ours, flat, cv::NORM_INF), 0.0) << to_string(p);
  }
}

TEST(Demosaic, BilinearMatchesOpenCvWithinOneLevel) {
  for (BayerPattern p : kPatterns) {
    const cv::Mat bayer = test::random_image({67, 41}, 7);
    cv::Mat ours, theirs;
    cv::cvtColor(bayer, theirs, opencv_bayer_to_bgr_code(p));
    demosaic_bilinear(bayer, p, ours, Isa::scalar);
    const auto d = test::compare(ours, theirs, kTolerance, {1, 1, 65, 39});
    EXPECT_EQ(d.count, 0) << to_string(p) << " max " << d.max;
  }
}

TEST(Demosaic, LightnessIsMaxPlusMinOverTwoOfTheBilinearColours) {
  for (BayerPattern p : kPatterns) {
    const cv::Mat bayer = test::random_image({64, 48}, 3);
    cv::Mat bgr, gray;
    demosaic_bilinear(bayer, p, bgr, Isa::scalar);
    demosaic_gray_lightness(bayer, p, gray, Isa::scalar);
    cv::Mat expected(bayer.size(), CV_8UC1);
    for (int y = 0; y < bgr.rows; ++y) {
      for (int x = 0; x < bgr.cols; ++x) {
        const auto c = bgr.at<cv::Vec3b>(y, x);
        expected.at<std::uint8_t>(y, x) =
            static_cast<std::uint8_t>((std::max({c[0], c[1], c[2]}) + std::min({c[0], c[1], c[2]})) / 2);
      }
    }
    EXPECT_EQ(cv::norm(gray, expected, cv::NORM_INF), 0.0) << to_string(p);
    // And against OpenCV's colours, within the demosaic tolerance.
    cv::Mat theirs;
    cv::cvtColor(bayer, theirs, opencv_bayer_to_bgr_code(p));
    cv::Mat mx, mn, lo;
    std::vector<cv::Mat> ch;
    cv::split(theirs, ch);
    cv::max(cv::max(ch[0], ch[1]), ch[2], mx);
    cv::min(cv::min(ch[0], ch[1]), ch[2], mn);
    mx.convertTo(mx, CV_16U);
    mn.convertTo(mn, CV_16U);
    cv::Mat sum = (mx + mn) / 2;  // rounds, so allow one more level
    sum.convertTo(lo, CV_8U);
    EXPECT_EQ(test::compare(gray, lo, kTolerance + 1, {1, 1, 62, 46}).count, 0);
  }
}

class DemosaicSimd : public testing::TestWithParam<Isa> {};

TEST_P(DemosaicSimd, IsBitExactWithScalar) {
  for (BayerPattern p : kPatterns) {
    for (cv::Size s : {cv::Size(2, 2), cv::Size(5, 3), cv::Size(131, 33), cv::Size(1440, 6)}) {
      const cv::Mat bayer = test::random_image(s, 11);
      cv::Mat a, b, ga, gb;
      demosaic_bilinear(bayer, p, a, Isa::scalar);
      demosaic_bilinear(bayer, p, b, GetParam());
      demosaic_gray_lightness(bayer, p, ga, Isa::scalar);
      demosaic_gray_lightness(bayer, p, gb, GetParam());
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << to_string(p) << " " << s;
      EXPECT_EQ(cv::norm(ga, gb, cv::NORM_INF), 0.0) << to_string(p) << " " << s;
    }
  }
}
INSTANTIATE_TEST_SUITE_P(Isa, DemosaicSimd, testing::ValuesIn(test::simd_isas()), test::isa_name);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(DemosaicSimd);

TEST(Demosaic, RejectsBadInput) {
  cv::Mat out;
  EXPECT_THROW(demosaic_bilinear(cv::Mat(1, 5, CV_8UC1, cv::Scalar(0)), BayerPattern::rggb, out), Error);
  EXPECT_THROW(demosaic_bilinear(cv::Mat(4, 4, CV_8UC3, cv::Scalar(0)), BayerPattern::rggb, out), Error);
  EXPECT_THROW(parse_bayer_pattern("rgbg"), Error);
  EXPECT_EQ(parse_bayer_pattern("GRBG"), BayerPattern::grbg);
}

}  // namespace
}  // namespace stereo
