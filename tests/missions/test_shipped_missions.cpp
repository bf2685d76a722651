// Every shipped mission is valid against the plugins this build makes, and
// the adaptive one runs frames end to end through the real plugins.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "aie/host/enhancement_chain.hpp"
#include "aie/host/plugin_instance.hpp"
#include "aie/sdk/params.hpp"

using namespace aie::host;

namespace {

PluginRegistry builtins() { return PluginRegistry::discover({{AIE_PLUGIN_DIR}, false, false}); }

// A textured frame with a colour cast; `gain` scales it (dark) and `veil`
// blends a bluish background in (turbid), as the water model of eq. (3) does.
cv::Mat scene(double gain, double veil) {
  cv::Mat img(240, 320, CV_8UC3);
  cv::RNG rng(11);
  cv::Mat noise(img.size(), CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(noise, img, cv::Size(0, 0), 2.0);
  cv::normalize(img, img, 0, 255, cv::NORM_MINMAX);
  cv::Mat f;
  img.convertTo(f, CV_32FC3, 1.0 / 255);
  f = f * (1.0 - veil) + cv::Scalar(0.75, 0.65, 0.35) * veil;
  f *= gain;
  f.convertTo(img, CV_8UC3, 255);
  return img;
}

}  // namespace

TEST(ShippedMissions, AllValidateAgainstTheBuiltPlugins) {
  auto reg = builtins();
  for (const char* name : {"default", "paper", "baseline", "clahe_only", "dcp_only"}) {
    SCOPED_TRACE(name);
    auto m = load_mission(name);
    EXPECT_NO_THROW(validate_mission(m, reg));
    EXPECT_NO_THROW(EnhancementChain(m, reg));
  }
}

// A fusion whose plans name an enhancer the mission does not load would fail
// every such frame at run time: the check refuses it, naming the parameter.
TEST(ShippedMissions, AFusionThatCanPlanAMissingEnhancerIsRefused) {
  auto reg = builtins();
  if (!reg.contains("aquavisnet")) GTEST_SKIP() << "aquavisnet is not built";
  const std::string adaptive = "name: \"m\"\nclassifier { plugin: \"aquavisnet\" }\n";
  auto error_of = [&](const std::string& text) {
    try {
      validate_mission(parse_mission(text, "m.pbtxt"), reg);
    } catch (const MissionError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string e = error_of(adaptive + "fusion { plugin: \"fusion\" }\nenhancers { plugin: \"clahe_sub\" }\n");
  EXPECT_NE(e.find("m.pbtxt:3:1: fusion: 'fusion' can plan 'dcp_uti' (its parameter turbid_enhancer, by default)"),
            std::string::npos)
      << e;
  // Pointed at a listed enhancer, the same fusion passes; at an unlisted one,
  // the parameter's own line is named.
  EXPECT_EQ(error_of(adaptive +
                     "fusion {\n  plugin: \"fusion\"\n  params { name: \"turbid_enhancer\" text: \"clahe_sub\" }\n}\n"
                     "enhancers { plugin: \"clahe_sub\" }\n"),
            "");
  e = error_of(adaptive +
               "fusion {\n  plugin: \"fusion\"\n  params { name: \"lowlight_enhancer\" text: \"dcp_uti\" }\n}\n"
               "enhancers { plugin: \"clahe_sub\" }\n");
  EXPECT_NE(e.find("m.pbtxt:5:3: fusion: 'fusion' can plan 'dcp_uti' (its parameter lowlight_enhancer)"),
            std::string::npos)
      << e;
}

TEST(ShippedMissions, FixedMissionsRunTheirEnhancer) {
  auto reg = builtins();
  const cv::Mat dark = scene(0.15, 0.0);
  auto clahe = load_mission("clahe_only");
  EnhancementChain c(clahe, reg, EnhancementChain::Options{true});
  auto r = c.process(dark, 0, 0.0);
  EXPECT_EQ(r.chain, "clahe_sub");
  EXPECT_GT(cv::mean(r.image)[1], cv::mean(dark)[1] * 1.5);  // visibly brighter

  auto base = load_mission("baseline");
  EnhancementChain b(base, reg);
  EXPECT_EQ(cv::norm(b.process(dark, 0, 0.0).image, dark, cv::NORM_INF), 0.0);
}

TEST(ShippedMissions, DefaultMissionAdaptsTheChainToTheWater) {
  auto reg = builtins();
  auto m = load_mission("default");
  EnhancementChain chain(m, reg, EnhancementChain::Options{true});
  auto r = chain.process(scene(0.12, 0.0), 0, 0.0);
  // Whatever the classifier says, the plan must be one the fusion strategy
  // makes for that label, and measured metrics must reach it.
  EXPECT_FALSE(r.label.empty());
  EXPECT_TRUE(r.assessment.metrics().has_brightness());
  const std::map<std::string, std::string> expected_chain = {
      {"normal", "none"}, {"lowlight", "clahe_sub"}, {"turbid", "dcp_uti>clahe_sub"}, {"lowlight_turbid", "dcp_uti>clahe_sub"}};
  ASSERT_TRUE(expected_chain.count(r.label)) << r.label;
  EXPECT_EQ(r.chain, expected_chain.at(r.label)) << r.plan.reason();
}

TEST(ShippedMissions, PaperMissionKeepsTheTurbidPlanToDcpUtiAlone) {
  auto reg = builtins();
  auto m = load_mission("paper");
  ASSERT_TRUE(m.config.has_fusion());
  const auto& fusion = m.config.fusion();
  Fusion paper(reg.get(fusion.plugin()), aie::sdk::to_param_set(fusion.params()));
  aie::v1::FrameAssessment a;
  a.set_label("turbid");
  a.mutable_metrics()->set_brightness(2.0);
  a.mutable_metrics()->set_uism(1.0);
  auto plan = paper.plan(a);
  ASSERT_EQ(plan.stages_size(), 1) << plan.reason();
  EXPECT_EQ(plan.stages(0).step().plugin(), "dcp_uti");
  for (const auto& p : plan.stages(0).step().params()) {
    if (p.name() == "denoise_sigma") {
      EXPECT_EQ(p.number(), 0.0);
    }
  }
  a.set_label("lowlight");
  a.mutable_metrics()->set_brightness(0.3);
  auto dark = paper.plan(a);
  ASSERT_EQ(dark.stages_size(), 1);
  for (const auto& p : dark.stages(0).step().params()) {
    if (p.name() == "denoise_sigma") {
      EXPECT_EQ(p.number(), 0.0);
    }
  }
}
