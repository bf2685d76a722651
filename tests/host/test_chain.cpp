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

namespace {

double metric(const StepReport& step, const std::string& name) {
  for (const auto& v : step.metrics.values())
    if (v.name() == name) return v.value();
  ADD_FAILURE() << step.plugin << " reports no metric " << name;
  return -1;
}

Mission parallel_mission(const std::string& enhancer) {
  return parse_mission("classifier { plugin: \"test_classifier\" }\n"
                       "fusion { plugin: \"test_fusion\" params { name: \"parallel\" flag: true }"
                       " params { name: \"enhancer\" text: \"" + enhancer + "\" } }\n"
                       "enhancers { plugin: \"" + enhancer + "\" }\n",
                       "parallel.pbtxt");
}

}  // namespace

TEST(EnhancementChain, AStatelessEnhancerGetsAnInstancePerBranch) {
  auto reg = fixtures();
  auto m = parallel_mission("test_invert_stateless");
  validate_mission(m, reg);
  EnhancementChain chain(m, reg);
  const cv::Mat dark = textured(30, 10);
  for (int frame = 0; frame < 3; ++frame) {
    auto r = chain.process(dark, frame, 0.05 * frame);
    ASSERT_FALSE(r.failed) << r.error;
    ASSERT_EQ(r.steps.size(), 2u);
    // Two instances, each called once per frame.
    EXPECT_EQ(metric(r.steps[0], "calls"), frame + 1);
    EXPECT_EQ(metric(r.steps[1], "calls"), frame + 1);
  }
}

TEST(EnhancementChain, AStatefulEnhancerKeepsOneInstanceThatSeesEveryCallInOrder) {
  auto reg = fixtures();
  auto m = parallel_mission("test_invert");  // declares no flags: run as stateful
  validate_mission(m, reg);
  EnhancementChain chain(m, reg);
  const cv::Mat dark = textured(30, 10);
  for (int frame = 0; frame < 3; ++frame) {
    auto r = chain.process(dark, frame, 0.05 * frame);
    ASSERT_FALSE(r.failed) << r.error;
    ASSERT_EQ(r.steps.size(), 2u);
    // One instance; the two branches call it one after the other, in branch order.
    EXPECT_EQ(metric(r.steps[0], "calls"), 2 * frame + 1);
    EXPECT_EQ(metric(r.steps[1], "calls"), 2 * frame + 2);
    EXPECT_EQ(metric(r.steps[1], "frame_index"), frame);
    // The fused result is the one of separate instances: inverted and untouched, averaged.
    cv::Scalar mean, sd;
    cv::meanStdDev(r.image, mean, sd);
    EXPECT_NEAR(mean[0], 127.5, 0.6);
  }
}

TEST(EnhancementChain, EveryCallGetsItsFrameAndTheRun) {
  auto reg = fixtures();
  auto m = parse_mission("enhancers { plugin: \"test_invert\" }\n"
                         "fixed_plan { stages { step { plugin: \"test_invert\" } } }\n",
                         "f.pbtxt");
  EnhancementChain chain(m, reg);
  const cv::Mat in = textured(100, 20);
  auto r0 = chain.process(in, 7, 0.35);
  auto r1 = chain.process(in, 8, 0.40);
  ASSERT_FALSE(r0.failed || r1.failed) << r0.error << r1.error;
  EXPECT_EQ(metric(r0.steps[0], "frame_known"), 1.0);
  EXPECT_EQ(metric(r0.steps[0], "frame_index"), 7.0);
  EXPECT_DOUBLE_EQ(metric(r0.steps[0], "timestamp"), 0.35);
  EXPECT_EQ(metric(r1.steps[0], "frame_index"), 8.0);
  EXPECT_DOUBLE_EQ(metric(r1.steps[0], "timestamp"), 0.40);
  const double run = metric(r0.steps[0], "run_id");
  EXPECT_NE(run, 0.0);
  EXPECT_EQ(metric(r1.steps[0], "run_id"), run);
  EXPECT_EQ(static_cast<double>(chain.run_id()), run);
  EXPECT_EQ(metric(r0.steps[0], "host_abi_minor"), AIE_ABI_MINOR);

  // A frame index that goes back is a new run, never an earlier frame of this one.
  auto again = chain.process(in, 0, 0.0);
  EXPECT_NE(metric(again.steps[0], "run_id"), run);
  // Another chain is another run.
  EnhancementChain other(m, reg);
  EXPECT_NE(other.run_id(), chain.run_id());
  EnhancementChain::Options given;
  given.run_id = 42;
  EnhancementChain named(m, reg, given);
  EXPECT_EQ(metric(named.process(in, 0, 0.0).steps[0], "run_id"), 42.0);
}

TEST(EnhancementChain, UnderStrictAFailureNamesTheFrameAndThePlugin) {
  auto reg = fixtures();
  auto m = adaptive_mission("", "params { name: \"throw_after\" integer: 0 }");
  EnhancementChain strict(m, reg, EnhancementChain::Options{true});
  try {
    strict.process(textured(30, 10), 5, 0.25);
    FAIL() << "strict chain passed a failed frame";
  } catch (const PluginError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("frame 5: plugin 'test_invert': enhance failed"), std::string::npos) << msg;
  }
}

TEST(PluginHostServices, APluginLogsIntoTheHostsLogAtItsLevel) {
  auto reg = fixtures();
  auto m = parse_mission("enhancers { plugin: \"test_invert\" params { name: \"log_calls\" flag: true } }\n"
                         "fixed_plan { stages { step { plugin: \"test_invert\" } } }\n",
                         "log.pbtxt");
  std::vector<std::string> lines;
  set_plugin_log_sink([&](int32_t level, const std::string& plugin, const std::string& line) {
    lines.push_back(std::to_string(level) + " " + plugin + ": " + line);
  });
  EnhancementChain chain(m, reg);
  ASSERT_TRUE(set_plugin_log_level("info"));
  chain.process(textured(100, 20), 3, 0.1);
  ASSERT_TRUE(set_plugin_log_level("warn"));  // the default: info lines are dropped
  chain.process(textured(100, 20), 4, 0.2);
  EXPECT_FALSE(set_plugin_log_level("loud"));
  set_plugin_log_sink({});
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], std::to_string(AIE_LOG_INFO) + " test_invert: call 1 on frame 3");
}
