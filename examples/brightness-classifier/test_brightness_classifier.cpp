// The plugin alone, through the C ABI, with the SDK's test harness.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "aie/sdk/testing.hpp"

namespace t = aie::sdk::testing;

namespace {

cv::Mat gray_level(int level) { return cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(level)); }

double p_of(const aie::v1::ClassifierResult& r, const std::string& label) {
  for (const auto& p : r.probabilities())
    if (p.label() == label) return p.probability();
  ADD_FAILURE() << "no probability for " << label;
  return -1;
}

}  // namespace

TEST(BrightnessClassifier, LoadsAsAStatelessClassifier) {
  t::Plugin plugin(PLUGIN_FILE);
  ASSERT_TRUE(plugin.ok()) << plugin.error();
  EXPECT_EQ(plugin.table().kind, AIE_KIND_CLASSIFIER);
  EXPECT_EQ(plugin.table().flags, AIE_FLAG_STATELESS);
}

TEST(BrightnessClassifier, DarkFramesAreLowlightAndBrightOnesNormal) {
  t::Plugin plugin(PLUGIN_FILE);
  auto inst = plugin.instance();
  ASSERT_TRUE(inst.ok()) << inst.error();
  auto dark = inst.classify(gray_level(20), t::frame(0));
  ASSERT_EQ(dark.status, AIE_OK) << dark.error;
  EXPECT_EQ(dark.result.label(), "lowlight");
  EXPECT_GT(p_of(dark.result, "lowlight"), 0.9);
  EXPECT_NEAR(p_of(dark.result, "lowlight") + p_of(dark.result, "normal"), 1.0, 1e-12);
  auto bright = inst.classify(gray_level(150), t::frame(1));
  EXPECT_EQ(bright.result.label(), "normal");
  // At the threshold, undecided.
  EXPECT_NEAR(p_of(inst.classify(gray_level(60)).result, "lowlight"), 0.5, 1e-9);
  // A higher threshold calls the same frame dark.
  auto strict = plugin.instance(t::params({{"dark_below", 200.0}}));
  EXPECT_EQ(strict.classify(gray_level(150)).result.label(), "lowlight");
}

TEST(BrightnessClassifier, RefusesBadParametersAndImages) {
  t::Plugin plugin(PLUGIN_FILE);
  const auto [status, error] = plugin.try_create(t::params({{"dark_below", 0.0}}));
  EXPECT_EQ(status, AIE_ERR_OUT_OF_RANGE);
  EXPECT_NE(error.find("dark_below"), std::string::npos) << error;
  EXPECT_EQ(plugin.try_create(t::params({{"threshold", 10.0}})).first, AIE_ERR_INVALID_ARGUMENT);
  auto inst = plugin.instance();
  auto r = inst.classify(cv::Mat(8, 8, CV_8UC1, cv::Scalar(5)));
  EXPECT_EQ(r.status, AIE_ERR_UNSUPPORTED_IMAGE);
}
