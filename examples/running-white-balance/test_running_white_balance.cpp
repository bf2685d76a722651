// The plugin alone, through the C ABI, with the SDK's test harness.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "aie/sdk/testing.hpp"

namespace t = aie::sdk::testing;

namespace {

// A frame of flat colour with a little texture, B G R means as given.
cv::Mat tinted(double b, double g, double r) {
  cv::Mat img(48, 64, CV_8UC3);
  cv::RNG rng(1);
  rng.fill(img, cv::RNG::UNIFORM, cv::Scalar(b - 10, g - 10, r - 10), cv::Scalar(b + 10, g + 10, r + 10));
  return img;
}

double spread(const cv::Mat& img) {
  const cv::Scalar m = cv::mean(img);
  return std::max({m[0], m[1], m[2]}) - std::min({m[0], m[1], m[2]});
}

}  // namespace

TEST(RunningWhiteBalance, LoadsAsAStatefulEnhancer) {
  t::Plugin plugin(PLUGIN_FILE);
  ASSERT_TRUE(plugin.ok()) << plugin.error();
  EXPECT_EQ(plugin.table().kind, AIE_KIND_ENHANCER);
  EXPECT_EQ(plugin.table().flags, AIE_FLAG_STATEFUL_IN_ORDER);
  EXPECT_EQ(plugin.descriptor().params_size(), 3);
}

TEST(RunningWhiteBalance, BalancesASteadyCastAndFollowsAChangeAtItsOwnPace) {
  t::Plugin plugin(PLUGIN_FILE);
  auto inst = plugin.instance(t::params({{"time_constant", 1.0}}));
  ASSERT_TRUE(inst.ok()) << inst.error();
  const cv::Mat green = tinted(140, 120, 40);  // the blue-green cast of water
  for (uint64_t i = 0; i < 40; ++i) {  // two seconds at 20 fps
    auto r = inst.enhance(green, {}, t::frame(i, 0.05 * i));
    ASSERT_EQ(r.status, AIE_OK) << r.error;
    if (i == 39) {
      EXPECT_LT(spread(r.image), 5.0);
      EXPECT_EQ(r.metrics["frames_averaged"], 40.0);
    }
  }
  // One red frame (a red object fills the view): the gains move little.
  auto r = inst.enhance(tinted(40, 60, 160), {}, t::frame(40, 2.0));
  ASSERT_EQ(r.status, AIE_OK) << r.error;
  EXPECT_GT(r.metrics["gain_r"], 2.0) << "still the water's gains";

  // A one-frame balance (time_constant 0) follows the red frame at once.
  auto instant = plugin.instance(t::params({{"time_constant", 0.0}}));
  auto once = instant.enhance(tinted(40, 60, 160), {}, t::frame(0, 0.0));
  EXPECT_LT(once.metrics["gain_r"], 1.0);
}

TEST(RunningWhiteBalance, ANewRunStartsAfreshAndSaysSo) {
  t::Plugin plugin(PLUGIN_FILE);
  auto inst = plugin.instance();
  for (uint64_t i = 0; i < 20; ++i) inst.enhance(tinted(140, 120, 40), {}, t::frame(i, 0.05 * i, 1));
  auto r = inst.enhance(tinted(40, 60, 160), {}, t::frame(0, 0.0, 2));
  ASSERT_EQ(r.status, AIE_OK) << r.error;
  EXPECT_EQ(r.metrics["frames_averaged"], 1.0);
  EXPECT_LT(r.metrics["gain_r"], 1.0);  // the new run's own colour
  const auto log = plugin.log();
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].level, AIE_LOG_DEBUG);
  EXPECT_NE(log[0].message.find("run 2 from frame 0"), std::string::npos) << log[0].message;
}

TEST(RunningWhiteBalance, WithoutAFrameContextEachFrameIsBalancedOnItsOwn) {
  t::Plugin plugin(PLUGIN_FILE);
  auto inst = plugin.instance({}, /*with_host=*/false);  // as a host of ABI 1.0 runs it
  ASSERT_TRUE(inst.ok()) << inst.error();
  inst.enhance(tinted(140, 120, 40));
  auto r = inst.enhance(tinted(40, 60, 160));
  ASSERT_EQ(r.status, AIE_OK) << r.error;
  EXPECT_EQ(r.metrics["frames_averaged"], 1.0);
}

TEST(RunningWhiteBalance, RefusesBadParametersAndImages) {
  t::Plugin plugin(PLUGIN_FILE);
  const auto [status, error] = plugin.try_create(t::params({{"time_constant", -1.0}}));
  EXPECT_EQ(status, AIE_ERR_OUT_OF_RANGE);
  EXPECT_NE(error.find("time_constant"), std::string::npos) << error;
  EXPECT_EQ(plugin.try_create(t::params({t::text("strength", "full")})).first, AIE_ERR_INVALID_ARGUMENT);

  auto inst = plugin.instance();
  auto r = inst.enhance(cv::Mat(8, 8, CV_8UC1, cv::Scalar(5)), {}, t::frame(0));
  EXPECT_EQ(r.status, AIE_ERR_UNSUPPORTED_IMAGE);
  EXPECT_NE(r.error.find("gray8"), std::string::npos) << r.error;
  // A per-call override out of range is refused for that call.
  r = inst.enhance(tinted(140, 120, 40), t::params({{"strength", 2.0}}), t::frame(1, 0.05));
  EXPECT_EQ(r.status, AIE_ERR_OUT_OF_RANGE);
}
