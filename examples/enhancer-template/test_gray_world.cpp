// The plugin alone, loaded through the C ABI as the host loads it, with the
// SDK's test harness (aie/sdk/testing.hpp).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "aie/sdk/testing.hpp"

namespace t = aie::sdk::testing;

TEST(GrayWorld, EqualisesTheChannelMeansOfATintedFrame) {
  t::Plugin plugin(PLUGIN_FILE);
  ASSERT_TRUE(plugin.ok()) << plugin.error();
  auto inst = plugin.instance();
  ASSERT_TRUE(inst.ok()) << inst.error();

  cv::Mat in(48, 64, CV_8UC3);
  cv::RNG rng(1);
  rng.fill(in, cv::RNG::UNIFORM, cv::Scalar(120, 100, 20), cv::Scalar(160, 140, 60));  // blue-green cast
  auto r = inst.enhance(in);
  ASSERT_EQ(r.status, AIE_OK) << r.error;
  const cv::Scalar m = cv::mean(r.image);
  EXPECT_NEAR(m[0], m[1], 3.0);
  EXPECT_NEAR(m[1], m[2], 3.0);
  EXPECT_EQ(r.metrics.size(), 3u);
  EXPECT_GT(r.metrics["gain_r"], 2.0);
}

TEST(GrayWorld, RefusesGrayFramesAndOutOfRangeParameters) {
  t::Plugin plugin(PLUGIN_FILE);
  auto inst = plugin.instance();
  auto r = inst.enhance(cv::Mat(8, 8, CV_8UC1, cv::Scalar(5)));
  EXPECT_EQ(r.status, AIE_ERR_UNSUPPORTED_IMAGE);
  EXPECT_NE(r.error.find("gray8"), std::string::npos) << r.error;
  const auto [status, error] = plugin.try_create(t::params({{"strength", 2.0}}));
  EXPECT_EQ(status, AIE_ERR_OUT_OF_RANGE);
  EXPECT_NE(error.find("strength"), std::string::npos) << error;
}
