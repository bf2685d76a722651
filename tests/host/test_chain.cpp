// The enhancement chain: fixed plans, adaptive plans, parallel groups, and a
// failing plugin that costs one frame, not the run.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "aie/host/enhancement_chain.hpp"
#include "test_helpers.hpp"

using namespace aie::host;

namespace {

PluginRegistry fixtures() { return PluginRegistry::discover({{AIE_FIXTURE_DIR}, false, false}); }

cv::Mat textured(uchar base, int amplitude) {
  cv::Mat img(60, 80, CV_8UC3);
  cv::RNG rng(7);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      for (int c = 0; c < 3; ++c)
        img.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uchar>(base + rng.uniform(-amplitude, amplitude + 1));
  return img;
}

const char* kAdaptive = R"(name: "adaptive"
classifier { plugin: "test_classifier" }
fusion { plugin: "test_fusion" PARAMS }
enhancers { plugin: "test_invert" ENHANCER_PARAMS }
)";

Mission adaptive_mission(const std::string& fusion_params, const std::string& enhancer_params = "") {
  std::string t = kAdaptive;
  t.replace(t.find("PARAMS"), 6, fusion_params);
  t.replace(t.find("ENHANCER_PARAMS"), 15, enhancer_params);
  return parse_mission(t, "adaptive.pbtxt");
}

}  // namespace

TEST(EnhancementChain, BaselineMissionPassesFramesThrough) {
  auto reg = fixtures();
  auto m = parse_mission("name: \"baseline\"\n", "b.pbtxt");
  validate_mission(m, reg);
  EnhancementChain chain(m, reg);
  const cv::Mat in = textured(100, 20);
  auto r = chain.process(in, 0, 0.0);
  EXPECT_FALSE(r.failed);
  EXPECT_EQ(r.chain, "none");
  EXPECT_EQ(cv::norm(r.image, in, cv::NORM_INF), 0.0);
}

TEST(EnhancementChain, FixedPlanRunsItsStepsInOrder) {
  auto reg = fixtures();
  auto m = parse_mission(R"(enhancers { plugin: "test_invert" }
fixed_plan { stages { step { plugin: "test_invert" } } stages { step { plugin: "test_invert" params { name: "amount" number: 0.5 } } } })",
                         "f.pbtxt");
  validate_mission(m, reg);
  EnhancementChain chain(m, reg);
  const cv::Mat in = textured(100, 20);
  auto r = chain.process(in, 3, 0.15);
  ASSERT_FALSE(r.failed) << r.error;
  EXPECT_EQ(r.chain, "test_invert>test_invert");
  ASSERT_EQ(r.steps.size(), 2u);
  // invert, then amount 0.5 maps everything to 127.5 -> 128 after rounding.
  cv::Scalar mean, sd;
  cv::meanStdDev(r.image, mean, sd);
  EXPECT_NEAR(mean[0], 127.5, 0.6);
  EXPECT_LT(sd[0], 0.6);
}

TEST(EnhancementChain, AdaptiveMissionFollowsTheClassifierAndFusion) {
  auto reg = fixtures();
  auto m = adaptive_mission("");
  validate_mission(m, reg);
  EnhancementChain chain(m, reg);
  const cv::Mat dark = textured(30, 10), bright = textured(150, 10);
  auto rd = chain.process(dark, 0, 0.0);
  ASSERT_FALSE(rd.failed) << rd.error;
  EXPECT_EQ(rd.label, "lowlight");
  EXPECT_EQ(rd.chain, "test_invert");
  EXPECT_TRUE(rd.assessment.metrics().has_brightness());
  EXPECT_TRUE(rd.assessment.metrics().has_uism());
  EXPECT_EQ(cv::norm(rd.image, cv::Scalar::all(255) - dark, cv::NORM_INF), 0.0);
  auto rb = chain.process(bright, 1, 0.05);
  EXPECT_EQ(rb.label, "normal");
  EXPECT_EQ(rb.chain, "none");
  EXPECT_EQ(cv::norm(rb.image, bright, cv::NORM_INF), 0.0);
}

TEST(EnhancementChain, ParallelGroupRunsBranchesAndFusesThem) {
  auto reg = fixtures();
  auto m = adaptive_mission("params { name: \"parallel\" flag: true }");
  validate_mission(m, reg);
  EnhancementChain chain(m, reg);
  const cv::Mat dark = textured(30, 10);
  auto r = chain.process(dark, 0, 0.0);
  ASSERT_FALSE(r.failed) << r.error;
  EXPECT_EQ(r.chain, "[test_invert|test_invert]");
  EXPECT_EQ(r.steps.size(), 2u);
  // Equal weights of the inverted and the untouched frame: 127.5 everywhere.
  cv::Scalar mean, sd;
  cv::meanStdDev(r.image, mean, sd);
  EXPECT_NEAR(mean[0], 127.5, 0.6);
  EXPECT_LT(sd[0], 0.6);
}

TEST(EnhancementChain, AFailingPluginCostsOneFrameNotTheRun) {
  auto reg = fixtures();
  auto m = adaptive_mission("", "params { name: \"throw_after\" integer: 1 }");
  validate_mission(m, reg);
  EnhancementChain chain(m, reg);
  const cv::Mat dark = textured(30, 10);
  EXPECT_FALSE(chain.process(dark, 0, 0.0).failed);
  auto bad = chain.process(dark, 1, 0.05);
  EXPECT_TRUE(bad.failed);
  EXPECT_NE(bad.error.find("deliberate failure"), std::string::npos) << bad.error;
  EXPECT_EQ(cv::norm(bad.image, dark, cv::NORM_INF), 0.0);  // passed through, flagged
  auto next = chain.process(dark, 2, 0.1);
  EXPECT_FALSE(next.failed) << next.error;

  EnhancementChain strict(m, reg, EnhancementChain::Options{true});
  strict.process(dark, 0, 0.0);
  EXPECT_THROW(strict.process(dark, 1, 0.05), PluginError);
}

TEST(FuseBranches, MaxContrastPrefersTheDetailedBranch) {
  const cv::Mat flat(40, 40, CV_8UC3, cv::Scalar::all(100));
  const cv::Mat detailed = textured(100, 60)(cv::Rect(0, 0, 40, 40)).clone();
  const cv::Mat fused = fuse_branches({flat, detailed}, {1.0, 1.0}, aie::v1::MAX_CONTRAST);
  const cv::Mat avg = fuse_branches({flat, detailed}, {1.0, 1.0}, aie::v1::WEIGHTED_AVERAGE);
  // The contrast-weighted result stays closer to the detailed branch than the plain mean does.
  EXPECT_LT(cv::norm(fused, detailed, cv::NORM_L2), 0.8 * cv::norm(avg, detailed, cv::NORM_L2));
  const cv::Mat only_second = fuse_branches({flat, detailed}, {0.0, 1.0}, aie::v1::WEIGHTED_AVERAGE);
  EXPECT_EQ(cv::norm(only_second, detailed, cv::NORM_INF), 0.0);
}
