// Behaviour of the metrics on synthetic images whose answer is known.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/metrics/metrics.hpp"

namespace m = aie::metrics;

namespace {
cv::Mat noisy_bgr(int w, int h, uint64_t seed) {
  cv::Mat img(h, w, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  return img;
}
}  // namespace

TEST(Brightness, MidGrayIsTwoAndScalesLinearly) {
  EXPECT_NEAR(m::average_brightness(cv::Mat(20, 20, CV_8UC3, cv::Scalar(127.5, 127.5, 127.5))),
              2.0 * 128 / 127.5, 1e-9);
  EXPECT_DOUBLE_EQ(m::average_brightness(cv::Mat(20, 20, CV_8UC1, cv::Scalar(51))), 0.8);
  EXPECT_DOUBLE_EQ(m::average_brightness(cv::Mat(20, 20, CV_8UC3, cv::Scalar(0, 0, 0))), 0.0);
  EXPECT_DOUBLE_EQ(m::average_brightness(cv::Mat(20, 20, CV_8UC3, cv::Scalar(255, 255, 255))), 4.0);
  // Luma weights: pure green is brighter than pure blue.
  const double g = m::average_brightness(cv::Mat(4, 4, CV_8UC3, cv::Scalar(0, 255, 0)));
  const double b = m::average_brightness(cv::Mat(4, 4, CV_8UC3, cv::Scalar(255, 0, 0)));
  EXPECT_NEAR(g, 4.0 * 0.587, 1e-9);
  EXPECT_NEAR(b, 4.0 * 0.114, 1e-9);
}

TEST(Validation, RefusesEmptyWrongTypeAndTooSmall) {
  const cv::Mat empty;
  EXPECT_THROW(m::average_brightness(empty), std::invalid_argument);
  EXPECT_THROW(m::uiqm(empty), std::invalid_argument);
  EXPECT_THROW(m::uciqe(empty), std::invalid_argument);
  EXPECT_THROW(m::uism(cv::Mat(32, 32, CV_8UC1, cv::Scalar(3))), std::invalid_argument);
  EXPECT_THROW(m::uiqm(cv::Mat(32, 32, CV_16UC3, cv::Scalar(3))), std::invalid_argument);
  EXPECT_THROW(m::uciqe(cv::Mat(32, 32, CV_8UC4, cv::Scalar(3))), std::invalid_argument);
  EXPECT_THROW(m::average_brightness(cv::Mat(32, 32, CV_32FC3, cv::Scalar(3))), std::invalid_argument);
  EXPECT_THROW(m::uiqm(cv::Mat(9, 64, CV_8UC3, cv::Scalar(3))), std::invalid_argument);  // < one 10x10 block
  EXPECT_THROW(m::uciqe(cv::Mat(1, 1, CV_8UC3, cv::Scalar(3))), std::invalid_argument);
  m::UiqmOptions bad;
  bad.block_size = 1;
  EXPECT_THROW(m::uiqm(noisy_bgr(32, 32, 1), bad), std::invalid_argument);
  try {
    m::uiqm(cv::Mat(4, 4, CV_8UC3));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("4x4"), std::string::npos) << e.what();
  }
}

TEST(Uiqm, FlatFramesAreFiniteAndZeroContrast) {
  for (double v : {0.0, 255.0, 90.0}) {
    const cv::Mat flat(48, 64, CV_8UC3, cv::Scalar(v, v, v));
    const auto q = m::uiqm(flat);
    EXPECT_TRUE(std::isfinite(q.uiqm));
    EXPECT_DOUBLE_EQ(q.uism, 0.0);
    EXPECT_DOUBLE_EQ(q.uiconm, 0.0);
    EXPECT_NEAR(q.uicm, 0.0, 1e-12);  // gray: RG = YB = 0
    EXPECT_TRUE(std::isfinite(m::uciqe(flat)));
    const auto all = m::measure(flat);
    EXPECT_TRUE(std::isfinite(all.uciqe) && std::isfinite(all.brightness));
  }
}

TEST(Uiqm, SharperAndMoreContrastedScoresHigher) {
  cv::Mat img = noisy_bgr(160, 120, 7);
  cv::Mat blurred;
  cv::GaussianBlur(img, blurred, cv::Size(0, 0), 3.0);
  EXPECT_GT(m::uism(img), m::uism(blurred));
  // logAMEE rewards local Michelson contrast up to 1/e: +-20 around 100
  // (ratio ~0.2) beats +-5 (ratio ~0.05).
  cv::Mat moderate, low;
  img.convertTo(moderate, -1, 40.0 / 255, 80);
  img.convertTo(low, -1, 10.0 / 255, 95);
  EXPECT_GT(m::uiconm(moderate), 1.5 * m::uiconm(low));
  EXPECT_GT(m::uiqm(moderate).uiqm, m::uiqm(low).uiqm);
}

TEST(Uicm, ColourfulScoresHigherThanGray) {
  cv::Mat colour = noisy_bgr(64, 64, 3);
  cv::Mat gray, gray3;
  cv::cvtColor(colour, gray, cv::COLOR_BGR2GRAY);
  cv::cvtColor(gray, gray3, cv::COLOR_GRAY2BGR);
  EXPECT_GT(m::uicm(colour), m::uicm(gray3) + 1.0);
}

TEST(Options, PaperConventionDiffersOnlyWhereDocumented) {
  const cv::Mat img = noisy_bgr(80, 80, 11);
  m::UiqmOptions paper;
  paper.convention = m::Convention::kPaper;
  // UISM: only lambda_b changes (0.144 -> 0.114), so the paper value is smaller.
  EXPECT_LT(m::uism(img, paper), m::uism(img));
  EXPECT_DOUBLE_EQ(m::uiconm(img, paper), m::uiconm(img));
  m::UciqeOptions abs_contrast;
  abs_contrast.convention = m::Convention::kPaper;
  // A narrow-range image: compatible con_l is relative to the image's range, so larger.
  cv::Mat narrow;
  img.convertTo(narrow, -1, 0.3, 80);
  EXPECT_GT(m::uciqe(narrow), m::uciqe(narrow, abs_contrast));
}

// Immerkaer's estimate: 0 on a flat or planar frame (the kernel cancels a
// plane), the sigma of white noise on a flat grey frame, the same on BGR
// (through OpenCV's grey) and on gray, and bad input refused.
TEST(NoiseSigma, IsTheSigmaOfWhiteNoiseAndZeroOnAPlane) {
  EXPECT_EQ(aie::metrics::noise_sigma(cv::Mat(32, 32, CV_8UC3, cv::Scalar::all(90))), 0.0);
  cv::Mat ramp(64, 64, CV_8UC1);
  for (int r = 0; r < ramp.rows; ++r)
    for (int c = 0; c < ramp.cols; ++c) ramp.at<uchar>(r, c) = static_cast<uchar>(r + 2 * c);
  EXPECT_EQ(aie::metrics::noise_sigma(ramp), 0.0);
  cv::Mat noise(480, 640, CV_32F), grey;
  cv::RNG rng(3);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 5.0);
  cv::Mat(noise + 128.0f).convertTo(grey, CV_8U);
  EXPECT_NEAR(aie::metrics::noise_sigma(grey), 5.0, 0.15);
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_DOUBLE_EQ(aie::metrics::noise_sigma(bgr), aie::metrics::noise_sigma(grey));
  EXPECT_THROW(aie::metrics::noise_sigma(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(aie::metrics::noise_sigma(cv::Mat(2, 2, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(aie::metrics::noise_sigma(cv::Mat(8, 8, CV_32FC1, cv::Scalar(0))), std::invalid_argument);
}

// Block contrast: 0 on a flat frame, std / mean of each 32x32 block (a block
// of two grey levels in equal halves, 60 and 100, reads 20 / 80), the median
// over blocks with black blocks skipped, pixels past the last whole block
// ignored, the same on BGR and gray, and bad input refused.
TEST(BlockContrast, IsTheMedianBlocksStdOverMean) {
  EXPECT_EQ(aie::metrics::block_contrast(cv::Mat(64, 64, CV_8UC3, cv::Scalar::all(90))), 0.0);
  EXPECT_EQ(aie::metrics::block_contrast(cv::Mat(64, 64, CV_8UC1, cv::Scalar(0))), 0.0);
  // Three blocks in a row: halves 60/100 (0.25), black (skipped), halves 90/110 (0.1);
  // and 20 columns past the last block that would change the median if read.
  cv::Mat g(32, 116, CV_8UC1, cv::Scalar(0));
  g(cv::Rect(0, 0, 16, 32)).setTo(60);
  g(cv::Rect(16, 0, 16, 32)).setTo(100);
  g(cv::Rect(64, 0, 32, 16)).setTo(90);
  g(cv::Rect(64, 16, 32, 16)).setTo(110);
  g(cv::Rect(96, 0, 20, 32)).setTo(200);
  EXPECT_NEAR(aie::metrics::block_contrast(g), 0.1, 1e-12) << "the lower of the two middle values";
  g(cv::Rect(32, 0, 32, 32)).setTo(50);  // a flat block (0) now makes three: median 0.1
  EXPECT_NEAR(aie::metrics::block_contrast(g), 0.1, 1e-12);
  cv::Mat bgr;
  cv::cvtColor(g, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_NEAR(aie::metrics::block_contrast(bgr), aie::metrics::block_contrast(g), 1e-9);
  EXPECT_THROW(aie::metrics::block_contrast(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(aie::metrics::block_contrast(cv::Mat(31, 64, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(aie::metrics::block_contrast(cv::Mat(32, 32, CV_32FC1, cv::Scalar(0))), std::invalid_argument);
}
