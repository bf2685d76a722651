// clahe_sub through the C ABI, on inputs whose answer is known.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "aie/metrics/metrics.hpp"
#include "plugin_abi.hpp"
#include "sub_clahe.hpp"

using aie::test::AbiInstance;
using aie::test::params;

namespace {

aie::host::PluginLibraryPtr plugin() { return aie::test::built_plugin("clahe_sub"); }

// A textured scene (smooth shapes plus fine noise), deterministic.
cv::Mat scene(int w, int h, uint64_t seed) {
  cv::Mat img(h, w, CV_8UC3);
  cv::RNG rng(seed);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double s = 0.5 + 0.25 * std::sin(x * 0.07) * std::cos(y * 0.05) +
                       0.2 * std::sin((x + 2 * y) * 0.013);
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(255 * s * 0.9 + rng.gaussian(8)),
                                          cv::saturate_cast<uint8_t>(255 * s + rng.gaussian(8)),
                                          cv::saturate_cast<uint8_t>(255 * s * 0.6 + rng.gaussian(8)));
    }
  return img;
}

// Spread of one channel between its 1st and 99th percentiles.
int percentile_spread(const cv::Mat& channel) {
  int hist[256] = {};
  for (int y = 0; y < channel.rows; ++y)
    for (int x = 0; x < channel.cols; ++x) ++hist[channel.at<uint8_t>(y, x)];
  const double n = static_cast<double>(channel.total());
  int lo = -1, hi = -1;
  double cum = 0;
  for (int v = 0; v < 256; ++v) {
    cum += hist[v];
    if (lo < 0 && cum / n > 0.01) lo = v;
    if (hi < 0 && cum / n >= 0.99) hi = v;
  }
  return hi - lo;
}

}  // namespace

TEST(ClaheSub, DescribesItsParametersWithRanges) {
  const auto d = plugin()->descriptor();
  EXPECT_EQ(d.name(), "clahe_sub");
  std::map<std::string, std::pair<double, double>> ranges;
  for (const auto& p : d.params()) ranges[p.name()] = {p.min(), p.max()};
  for (const char* n : {"beta_b", "beta_g", "beta_r"}) {
    ASSERT_TRUE(ranges.count(n)) << n;
    EXPECT_EQ(ranges[n], std::make_pair(0.0, 1.0));
  }
  EXPECT_EQ(ranges["grid_cols"], std::make_pair(8.0, 16.0));
  EXPECT_EQ(ranges["grid_rows"], std::make_pair(8.0, 16.0));
}

TEST(ClaheSub, RefusesOutOfRangeAndUnknownParametersAtCreate) {
  std::string err;
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"beta_g", 1.5}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_NE(err.find("beta_g"), std::string::npos) << err;
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"grid_cols", 4}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"grid_rows", 17}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"beta_r", -0.1}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"gamma", 1}}), &err), AIE_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"grid_cols", 8.5}}), &err), AIE_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"beta_b", 0.3}, {"grid_cols", 12}}), &err), AIE_OK) << err;
  // Per-call overrides are validated the same way.
  AbiInstance inst(plugin());
  const auto r = inst.enhance(scene(64, 64, 1), params({{"beta_b", 2.0}}));
  EXPECT_EQ(r.status, AIE_ERR_OUT_OF_RANGE);
  EXPECT_NE(r.error.find("beta_b"), std::string::npos) << r.error;
  // A valid override applies to that call only (how the fusion plugin adapts per frame).
  const cv::Mat img = scene(128, 128, 2);
  const auto base = inst.enhance(img);
  const auto strong = inst.enhance(img, params({{"beta_g", 0.2}, {"grid_cols", 16}}));
  const auto again = inst.enhance(img);
  ASSERT_EQ(strong.status, AIE_OK) << strong.error;
  EXPECT_GT(strong.metrics.at("clip_threshold_g"), base.metrics.at("clip_threshold_g"));
  EXPECT_GT(cv::norm(strong.image, base.image, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(again.image, base.image, cv::NORM_INF), 0.0);
}

TEST(ClaheSub, WidensEveryChannelOfADarkLowContrastImageAndRaisesUiqm) {
  // Dark, low contrast: values squeezed into about [6, 45], channels unequal.
  cv::Mat dark;
  scene(320, 240, 5).convertTo(dark, -1, 0.15, 6);
  AbiInstance inst(plugin(), params({{"beta_b", 0.02}, {"beta_g", 0.02}, {"beta_r", 0.02}}));
  const auto r = inst.enhance(dark);
  ASSERT_EQ(r.status, AIE_OK) << r.error;
  cv::Mat before[3], after[3];
  cv::split(dark, before);
  cv::split(r.image, after);
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(percentile_spread(after[c]), 2 * percentile_spread(before[c]))
        << "channel " << c << ": " << percentile_spread(before[c]) << " -> " << percentile_spread(after[c]);
  }
  const double q_before = aie::metrics::uiqm(dark).uiqm, q_after = aie::metrics::uiqm(r.image).uiqm;
  EXPECT_GT(q_after, q_before * 1.2) << q_before << " -> " << q_after;
  EXPECT_GT(aie::metrics::average_brightness(r.image), aie::metrics::average_brightness(dark));
  // Reported clip thresholds follow equation (2) for the average tile.
  const double tile = 320.0 * 240 / 64, n_a = tile / 256;
  EXPECT_NEAR(r.metrics.at("clip_threshold_g"), n_a + 0.02 * (tile - n_a), 1e-9);
  EXPECT_GT(r.metrics.at("clipped_fraction_r"), 0.0);
}

TEST(ClaheSub, MappingIsContinuousAcrossTileBorders) {
  // The background brightens from the top-left to the bottom-right, so every
  // tile maps the grey level 128 differently; a constant stripe of 128 through
  // all tiles must come out without a jump at any tile border.
  const int w = 256, h = 256;
  cv::Mat img(h, w, CV_8UC3);
  cv::RNG rng(9);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const auto v = cv::saturate_cast<uint8_t>(40 + 180.0 * (x + y) / (w + h) + rng.gaussian(12));
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
    }
  const int stripe = 100;
  img.row(stripe).setTo(cv::Scalar(128, 128, 128));
  AbiInstance inst(plugin(), params({{"beta_b", 0.05}, {"beta_g", 0.05}, {"beta_r", 0.05}}));
  const auto r = inst.enhance(img);
  ASSERT_EQ(r.status, AIE_OK) << r.error;
  int max_step = 0, lo = 255, hi = 0;
  for (int x = 0; x + 1 < w; ++x) {
    const int a = r.image.at<cv::Vec3b>(stripe, x)[1], b = r.image.at<cv::Vec3b>(stripe, x + 1)[1];
    max_step = std::max(max_step, std::abs(a - b));
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  // Tiles are 32 px wide: without interpolation the stripe would step by
  // about (hi - lo) / 8 at each border.
  EXPECT_GT(hi - lo, 80) << "the tiles' mappings should differ, else the test shows nothing";
  EXPECT_LE(max_step, 4) << "a jump along a constant stripe means a seam at a tile border";
}

TEST(ClaheSub, RedistributionLeavesNoBinAboveTheClipThreshold) {
  // A peaky tile histogram: 4096 pixels in a few bins.
  int iterated[256] = {}, once[256] = {};
  const int area = 64 * 64;
  for (int v : {10, 11, 12, 200}) iterated[v] = once[v] = area / 8;
  for (int v = 0; v < 256; ++v) iterated[v] = once[v] += (v % 3 == 0) ? 4 : 0;
  int total = 0;
  for (int v = 0; v < 256; ++v) total += iterated[v];
  const double beta = 0.01;
  const int limit = aie::clahe_sub::clip_limit(total, beta);
  EXPECT_EQ(limit, static_cast<int>(std::floor(total / 256.0 + beta * (total - total / 256.0))));
  aie::clahe_sub::clip_and_redistribute(iterated, total, beta);
  aie::clahe_sub::clip_and_redistribute_once(once, total, beta);
  int sum_iterated = 0, sum_once = 0, above_once = 0;
  for (int v = 0; v < 256; ++v) {
    EXPECT_LE(iterated[v], limit) << "bin " << v;
    sum_iterated += iterated[v];
    sum_once += once[v];
    above_once += once[v] > limit;
  }
  EXPECT_EQ(sum_iterated, total);
  EXPECT_EQ(sum_once, total);
  EXPECT_GT(above_once, 0) << "a single pass leaves bins above the limit: what iteration fixes";
}

TEST(ClaheSub, AgreesWithOpenCvClaheOnOneChannelWithMatchedSettings) {
  // Same input in all three channels; OpenCV's clipLimit c = 1 + 255 beta gives
  // the same integer clip limit. With a single redistribution pass (iterate =
  // false, OpenCV's way) the results agree up to rounding; the paper's
  // repeated redistribution (the default) differs only where tiles clip.
  cv::Mat gray;
  cv::cvtColor(scene(640, 480, 3), gray, cv::COLOR_BGR2GRAY);
  cv::Mat gray_bgr;
  cv::cvtColor(gray, gray_bgr, cv::COLOR_GRAY2BGR);
  for (bool iterate : {false, true}) {
    for (double beta : {1.0, 1.0 / 255, 0.01, 0.05}) {
      auto ps = params({{"beta_b", beta}, {"beta_g", beta}, {"beta_r", beta}});
      aie::test::with_flag(ps, "iterate", iterate);
      AbiInstance inst(plugin(), ps);
      const auto r = inst.enhance(gray_bgr);
      ASSERT_EQ(r.status, AIE_OK) << r.error;
      cv::Mat ours;
      cv::extractChannel(r.image, ours, 1);
      cv::Mat theirs;
      cv::createCLAHE(1.0 + 255.0 * beta, cv::Size(8, 8))->apply(gray, theirs);
      cv::Mat diff;
      cv::absdiff(ours, theirs, diff);
      double max_diff = 0;
      cv::minMaxLoc(diff, nullptr, &max_diff);
      const double mean_diff = cv::mean(diff)[0];
      if (!iterate || beta == 1.0) {
        EXPECT_LE(max_diff, 1.0) << "beta " << beta << " iterate " << iterate;
        EXPECT_LT(mean_diff, 0.05) << "beta " << beta << " iterate " << iterate;
      } else {
        EXPECT_LT(mean_diff, 5.0) << "beta " << beta;
        std::cout << "beta " << beta << ": iterated redistribution differs from cv::CLAHE by "
                  << mean_diff << " levels on average, " << max_diff << " at most\n";
      }
    }
  }
}

TEST(ClaheSub, RefusesImagesItCannotTakeWithAClearError) {
  AbiInstance inst(plugin());
  const auto check = [&](const cv::Mat& img, const std::string& expect) {
    const auto r = inst.enhance(img);
    EXPECT_EQ(r.status, AIE_ERR_UNSUPPORTED_IMAGE) << expect;
    EXPECT_NE(r.error.find(expect), std::string::npos) << r.error;
  };
  check(cv::Mat(), "empty");
  check(cv::Mat(1, 1, CV_8UC3, cv::Scalar(9, 9, 9)), "too small");
  check(cv::Mat(15, 200, CV_8UC3, cv::Scalar(9, 9, 9)), "too small");
  check(cv::Mat(64, 64, CV_8UC1, cv::Scalar(9)), "gray8");
  check(cv::Mat(64, 64, CV_16UC1, cv::Scalar(9)), "gray16");
  check(cv::Mat(64, 64, CV_8UC4, cv::Scalar(9, 9, 9, 9)), "bgra8");
}

TEST(ClaheSub, HandlesOddSizesAndFlatFrames) {
  AbiInstance inst(plugin(), params({{"grid_cols", 12}, {"grid_rows", 9}}));
  const auto odd = inst.enhance(scene(101, 77, 4));  // not divisible by the grid
  ASSERT_EQ(odd.status, AIE_OK) << odd.error;
  EXPECT_EQ(odd.image.size(), cv::Size(101, 77));
  const auto black = inst.enhance(cv::Mat(60, 80, CV_8UC3, cv::Scalar::all(0)));
  ASSERT_EQ(black.status, AIE_OK) << black.error;
  double lo, hi;
  cv::minMaxLoc(black.image.reshape(1), &lo, &hi);
  EXPECT_EQ(lo, hi) << "a flat frame stays flat, also with a grid that does not divide it";
  EXPECT_LT(hi, 16) << "black stays dark";
  const auto white = inst.enhance(cv::Mat(60, 80, CV_8UC3, cv::Scalar::all(255)));
  ASSERT_EQ(white.status, AIE_OK) << white.error;
  cv::minMaxLoc(white.image.reshape(1), &lo, &hi);
  EXPECT_EQ(lo, 255);
  for (const auto& [name, value] : white.metrics) EXPECT_TRUE(std::isfinite(value)) << name;
}

TEST(ClaheSub, IsDeterministic) {
  AbiInstance inst(plugin());
  const cv::Mat img = scene(200, 150, 8);
  const auto a = inst.enhance(img), b = inst.enhance(img);
  ASSERT_EQ(a.status, AIE_OK);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
}
