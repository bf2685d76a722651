// The fusion plugin through the ABI: which plan for which frame, and plans
// whose parameters the real enhancers accept.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "aie/host/plugin_instance.hpp"
#include "aie/host/plugin_registry.hpp"
#include "aie/sdk/params.hpp"

using namespace aie::host;

namespace {

PluginRegistry builtins() { return PluginRegistry::discover({{AIE_PLUGIN_DIR}, false, false}); }

aie::v1::FrameAssessment frame(const std::string& label, double brightness, double uism) {
  aie::v1::FrameAssessment a;
  a.set_label(label);
  a.mutable_metrics()->set_brightness(brightness);
  a.mutable_metrics()->set_uism(uism);
  return a;
}

double param(const aie::v1::Step& s, const std::string& name) {
  for (const auto& p : s.params())
    if (p.name() == name) return p.value_case() == aie::v1::Param::kInteger ? p.integer() : p.number();
  ADD_FAILURE() << "no parameter " << name << " in step " << s.plugin();
  return 0;
}

// A one-parameter set for creating the plugin with a non-default setting.
aie::v1::ParamSet setting(const std::string& name, bool flag) {
  aie::v1::ParamSet ps;
  auto* p = ps.add_params();
  p->set_name(name);
  p->set_flag(flag);
  return ps;
}
aie::v1::ParamSet setting(const std::string& name, const char* text) {
  aie::v1::ParamSet ps;
  auto* p = ps.add_params();
  p->set_name(name);
  p->set_text(text);
  return ps;
}

// The plan's overrides must be accepted by the enhancer it names.
void expect_valid(const PluginRegistry& reg, const aie::v1::Step& s) {
  auto lib = reg.get(s.plugin(), AIE_KIND_ENHANCER, "enhancer");
  std::vector<aie::v1::ParamSpec> specs(lib->descriptor().params().begin(), lib->descriptor().params().end());
  EXPECT_NO_THROW(aie::sdk::Params(specs, aie::sdk::to_param_set(s.params()), s.plugin()));
}

}  // namespace

TEST(FusionPlugin, NormalFramesAreLeftAlone) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"));
  auto plan = f.plan(frame("normal", 2.0, 6.0));
  EXPECT_EQ(plan.stages_size(), 0);
  EXPECT_NE(plan.reason().find("normal"), std::string::npos);
}

TEST(FusionPlugin, DarkerFramesGetStrongerSubClahe) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"));
  double last_beta = 0;
  int last_grid = 0;
  for (double b : {1.4, 1.1, 0.7, 0.4, 0.2, 0.05}) {
    auto plan = f.plan(frame("lowlight", b, 5.0));
    ASSERT_EQ(plan.stages_size(), 1);
    const auto& s = plan.stages(0).step();
    EXPECT_EQ(s.plugin(), "clahe_sub");
    expect_valid(reg, s);
    const double beta = param(s, "beta_g");
    const int grid = static_cast<int>(param(s, "grid_cols"));
    EXPECT_GE(beta, last_beta) << "brightness " << b;
    EXPECT_GE(grid, last_grid) << "brightness " << b;
    EXPECT_EQ(param(s, "beta_r"), beta);
    last_beta = beta;
    last_grid = grid;
  }
  EXPECT_EQ(last_grid, 16);  // darkest: the finest grid
  EXPECT_DOUBLE_EQ(param(f.plan(frame("lowlight", 0.05, 5.0)).stages(0).step(), "denoise_sigma"), 2.0);
  EXPECT_LT(param(f.plan(frame("lowlight", 1.4, 5.0)).stages(0).step(), "denoise_sigma"), 1.0);
  EXPECT_DOUBLE_EQ(last_beta, 0.03);
  auto bright = f.plan(frame("lowlight", 1.4, 5.0));
  EXPECT_EQ(param(bright.stages(0).step(), "grid_rows"), 8);
}

TEST(FusionPlugin, BlurrierFramesGetMoreDehazingClarityAndPreSmoothing) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"));
  auto murky = f.plan(frame("turbid", 2.0, 0.8));
  auto mild = f.plan(frame("turbid", 2.0, 5.0));
  ASSERT_EQ(murky.stages_size(), 2);
  const auto& a = murky.stages(0).step();
  const auto& b = mild.stages(0).step();
  EXPECT_EQ(a.plugin(), "dcp_uti");
  expect_valid(reg, a);
  expect_valid(reg, b);
  EXPECT_GT(param(a, "omega"), param(b, "omega"));
  EXPECT_GT(param(a, "clarity"), param(b, "clarity"));
  // Thicker water: the recovery divides by a smaller t, so more pre-smoothing.
  EXPECT_GT(param(a, "denoise_sigma"), param(b, "denoise_sigma"));
  EXPECT_DOUBLE_EQ(param(a, "denoise_sigma"), 1.5);
}

TEST(FusionPlugin, TurbidFramesAreEqualisedAfterDehazingUnlessAskedForThePapersPlan) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"));
  auto plan = f.plan(frame("turbid", 2.0, 2.0));
  ASSERT_EQ(plan.stages_size(), 2);
  EXPECT_EQ(plan.stages(0).step().plugin(), "dcp_uti");
  const auto& eq = plan.stages(1).step();
  EXPECT_EQ(eq.plugin(), "clahe_sub");
  expect_valid(reg, eq);
  EXPECT_EQ(param(eq, "grid_cols"), 8);
  EXPECT_DOUBLE_EQ(param(eq, "beta_b"), 0.01);
  EXPECT_DOUBLE_EQ(param(eq, "denoise_sigma"), 1.0);
  EXPECT_NE(plan.reason().find("equalise"), std::string::npos) << plan.reason();

  Fusion paper(reg.get("fusion"), setting("equalise_after_dehaze", false));
  auto only = paper.plan(frame("turbid", 2.0, 2.0));
  ASSERT_EQ(only.stages_size(), 1);
  EXPECT_EQ(only.stages(0).step().plugin(), "dcp_uti");
}

TEST(FusionPlugin, LowlightTurbidIsSerialByDefaultAndParallelOnRequest) {
  auto reg = builtins();
  Fusion serial(reg.get("fusion"));
  auto plan = serial.plan(frame("lowlight_turbid", 0.3, 1.0));
  ASSERT_EQ(plan.stages_size(), 2);
  EXPECT_EQ(plan.stages(0).step().plugin(), "dcp_uti");
  EXPECT_EQ(plan.stages(1).step().plugin(), "clahe_sub");

  Fusion parallel(reg.get("fusion"), setting("combined", "parallel"));
  auto pp = parallel.plan(frame("lowlight_turbid", 0.3, 1.0));
  ASSERT_EQ(pp.stages_size(), 1);
  ASSERT_TRUE(pp.stages(0).has_parallel());
  const auto& g = pp.stages(0).parallel();
  ASSERT_EQ(g.branches_size(), 2);
  EXPECT_EQ(g.branches(0).steps(0).plugin(), "clahe_sub");
  EXPECT_EQ(g.branches(1).steps(0).plugin(), "dcp_uti");
  EXPECT_GT(g.branches(0).weight(), 0);
  // Darker than turbid -> the low-light branch weighs more, and the other way round.
  auto dark = parallel.plan(frame("lowlight_turbid", 0.2, 4.5)).stages(0).parallel();
  EXPECT_GT(dark.branches(0).weight(), dark.branches(1).weight());
  auto murky = parallel.plan(frame("lowlight_turbid", 1.1, 1.0)).stages(0).parallel();
  EXPECT_LT(murky.branches(0).weight(), murky.branches(1).weight());
}

TEST(FusionPlugin, RefusesUnknownLabelsMissingMeasurementsAndBadSettings) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"));
  try {
    f.plan(frame("foggy", 1.0, 1.0));
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown label 'foggy'"), std::string::npos) << e.what();
  }
  aie::v1::FrameAssessment no_uism;
  no_uism.set_label("turbid");
  EXPECT_THROW(f.plan(no_uism), PluginError);
  EXPECT_NO_THROW(f.plan(frame("normal", 2.0, 5.0)));  // the instance carries on

  aie::v1::ParamSet ps;
  auto* p = ps.add_params();
  p->set_name("uism_clear");
  p->set_number(0.5);  // under uism_turbid
  EXPECT_THROW(Fusion(reg.get("fusion"), ps), PluginError);
}

namespace {

// A frame as the host assesses it: label, class probabilities and the three
// measurements the checks read.
aie::v1::FrameAssessment measured(const std::string& label, double brightness, double contrast,
                                  std::vector<std::pair<std::string, double>> probabilities = {}) {
  auto a = frame(label, brightness, 3.0);
  a.mutable_metrics()->set_contrast(contrast);
  for (const auto& [l, p] : probabilities) {
    auto* c = a.add_probabilities();
    c->set_label(l);
    c->set_probability(p);
  }
  return a;
}

std::string plugins_of(const aie::v1::EnhancementPlan& plan) {
  std::string s;
  for (const auto& st : plan.stages()) {
    if (st.has_step()) s += (s.empty() ? "" : ">") + st.step().plugin();
    if (st.has_parallel()) s += (s.empty() ? "" : ">") + std::string("parallel");
  }
  return s.empty() ? "none" : s;
}

aie::v1::ParamSet numbers(std::vector<std::pair<std::string, double>> values) {
  aie::v1::ParamSet ps;
  for (const auto& [name, v] : values) {
    auto* p = ps.add_params();
    p->set_name(name);
    p->set_number(v);
  }
  return ps;
}

}  // namespace

// A classifier that has never seen the water can be sure and wrong: a daylit
// frame (brightness of clear water) is not equalised, and a frame with the
// contrast of unveiled water is not dehazed, whatever the label says; the
// reason says which check held the enhancer back.
TEST(FusionPlugin, ALabelIsTreatedOnlyWhereTheFramesMeasurementsBackIt) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"));
  auto clear_turbid = f.plan(measured("turbid", 1.7, 0.19));
  EXPECT_EQ(plugins_of(clear_turbid), "none");
  EXPECT_NE(clear_turbid.reason().find("not turbid: contrast 0.19"), std::string::npos) << clear_turbid.reason();
  EXPECT_EQ(plugins_of(f.plan(measured("turbid", 1.9, 0.08))), "dcp_uti>clahe_sub");

  auto bright_dark = f.plan(measured("lowlight", 1.65, 0.19));
  EXPECT_EQ(plugins_of(bright_dark), "none");
  EXPECT_NE(bright_dark.reason().find("not dark: brightness 1.65"), std::string::npos) << bright_dark.reason();
  EXPECT_EQ(plugins_of(f.plan(measured("lowlight", 0.5, 0.4))), "clahe_sub");

  // Both claims checked apart: a daylit, veiled frame called dark and turbid is only dehazed.
  EXPECT_EQ(plugins_of(f.plan(measured("lowlight_turbid", 1.7, 0.2))), "none");
  EXPECT_EQ(plugins_of(f.plan(measured("lowlight_turbid", 1.7, 0.08))), "dcp_uti>clahe_sub");
  // In the dark the lamp's spot sets the contrast: the label decides the veil.
  EXPECT_EQ(plugins_of(f.plan(measured("lowlight_turbid", 0.3, 0.4))), "dcp_uti>clahe_sub");
}

// Where the classifier is unsure of a degradation (its probability, summed
// over the labels that have it, under min_confidence), the plan leaves that
// degradation out: the lighter plan.
TEST(FusionPlugin, AnUnsureClassifierGetsTheLighterPlan) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"));
  // A held lowlight_turbid label whose veil the last network runs doubt: P(turbid) = 0.4.
  auto unsure = f.plan(measured("lowlight_turbid", 0.3, 0.1,
                                {{"normal", 0.15}, {"lowlight", 0.45}, {"turbid", 0.05}, {"lowlight_turbid", 0.35}}));
  EXPECT_EQ(plugins_of(unsure), "clahe_sub");
  EXPECT_NE(unsure.reason().find("not turbid: P(turbid) 0.4"), std::string::npos) << unsure.reason();
  auto sure = f.plan(measured("lowlight_turbid", 0.3, 0.1,
                              {{"normal", 0.05}, {"lowlight", 0.25}, {"turbid", 0.1}, {"lowlight_turbid", 0.6}}));
  EXPECT_EQ(plugins_of(sure), "dcp_uti>clahe_sub");
  auto doubt_all = f.plan(measured("turbid", 1.9, 0.05, {{"normal", 0.6}, {"turbid", 0.4}}));
  EXPECT_EQ(plugins_of(doubt_all), "none");
}

// The checks are parameters: off, the label alone decides (the paper's strategy).
TEST(FusionPlugin, TheChecksCanBeTurnedOff) {
  auto reg = builtins();
  Fusion off(reg.get("fusion"),
             numbers({{"min_confidence", 0.0}, {"dark_max_brightness", 4.0}, {"turbid_max_contrast", 1.0}}));
  EXPECT_EQ(plugins_of(off.plan(measured("turbid", 1.7, 0.19, {{"normal", 0.6}, {"turbid", 0.4}}))),
            "dcp_uti>clahe_sub");
  EXPECT_EQ(plugins_of(off.plan(measured("lowlight", 1.65, 0.19))), "clahe_sub");
}

// Equalising a dark frame pays where its noise is high: with dark_min_noise
// set, a clean dark frame is left unequalised and says why, a noisy one is
// equalised as before, and a clean dark turbid frame keeps its dehazing (the
// contrast check still sees it as dark, so the lamp's spot does not veto it).
TEST(FusionPlugin, ACleanDarkFrameIsNotEqualisedWhenAskedButStillDehazed) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"), numbers({{"dark_min_noise", 2.0}}));
  auto with_noise = [](aie::v1::FrameAssessment a, double noise) {
    a.mutable_metrics()->set_noise(noise);
    return a;
  };
  auto clean = f.plan(with_noise(measured("lowlight", 0.5, 0.4), 1.5));
  EXPECT_EQ(plugins_of(clean), "none");
  EXPECT_NE(clean.reason().find("not equalised: noise 1.5 < 2"), std::string::npos) << clean.reason();
  EXPECT_EQ(plugins_of(f.plan(with_noise(measured("lowlight", 0.5, 0.4), 3.0))), "clahe_sub");
  auto clean_turbid = f.plan(with_noise(measured("lowlight_turbid", 0.3, 0.4), 1.5));
  ASSERT_FALSE(clean_turbid.stages().empty()) << clean_turbid.reason();
  EXPECT_EQ(clean_turbid.stages(0).step().plugin(), "dcp_uti") << clean_turbid.reason();
  // Off by default, and a host that sends no noise vetoes nothing.
  Fusion by_default(reg.get("fusion"));
  EXPECT_EQ(plugins_of(by_default.plan(with_noise(measured("lowlight", 0.5, 0.4), 0.5))), "clahe_sub");
  EXPECT_EQ(plugins_of(f.plan(measured("lowlight", 0.5, 0.4))), "clahe_sub");
}

// In the dark the lamp's spot sets the RMS contrast, but small blocks do not
// see it: with dark_turbid_max_block_contrast set, a dark frame labelled
// lowlight_turbid whose block contrast is over it loses its dehazing, says
// why, and keeps its equalisation; one under it is dehazed as before; a
// turbid frame that is not dark is left to the RMS contrast check.
TEST(FusionPlugin, ADarkFrameWithBlockContrastIsNotDehazedWhenAskedButStillEqualised) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"), numbers({{"dark_turbid_max_block_contrast", 0.08}}));
  auto with_blocks = [](aie::v1::FrameAssessment a, double block) {
    a.mutable_metrics()->set_block_contrast(block);
    return a;
  };
  auto clear = f.plan(with_blocks(measured("lowlight_turbid", 0.5, 0.4), 0.12));
  EXPECT_EQ(plugins_of(clear), "clahe_sub");
  EXPECT_NE(clear.reason().find("not turbid: block contrast 0.12 > 0.08"), std::string::npos) << clear.reason();
  EXPECT_EQ(plugins_of(f.plan(with_blocks(measured("lowlight_turbid", 0.5, 0.4), 0.04))), "dcp_uti>clahe_sub");
  EXPECT_EQ(plugins_of(f.plan(with_blocks(measured("turbid", 1.9, 0.08), 0.12))), "dcp_uti>clahe_sub");
  // Off by default, and a host that sends no block contrast vetoes nothing.
  Fusion by_default(reg.get("fusion"));
  EXPECT_EQ(plugins_of(by_default.plan(with_blocks(measured("lowlight_turbid", 0.5, 0.4), 0.5))),
            "dcp_uti>clahe_sub");
  EXPECT_EQ(plugins_of(f.plan(measured("lowlight_turbid", 0.5, 0.4))), "dcp_uti>clahe_sub");
}

namespace {

// A frame of a run at 20 fps.
FrameContext at(uint64_t index, uint64_t run = 1) {
  FrameContext c;
  c.index = index;
  c.timestamp = 0.05 * static_cast<double>(index);
  c.run_id = run;
  return c;
}

double lowlight_param(Fusion& f, double brightness, const FrameContext* c, const char* name = "beta_g") {
  const auto plan = f.plan(frame("lowlight", brightness, 5.0), c);
  EXPECT_EQ(plan.stages_size(), 1);
  return plan.stages_size() == 1 ? param(plan.stages(0).step(), name) : -1;
}

aie::v1::ParamSet smoothing(double seconds) {
  aie::v1::ParamSet ps;
  auto* p = ps.add_params();
  p->set_name("smoothing_time");
  p->set_number(seconds);
  return ps;
}

}  // namespace

TEST(FusionSmoothing, MeasurementNoiseOfSteadyWaterNoLongerMovesTheParameters) {
  auto reg = builtins();
  Fusion raw(reg.get("fusion"), smoothing(0));
  Fusion smoothed(reg.get("fusion"));
  double raw_change = 0, smoothed_change = 0, last_raw = 0, last_smoothed = 0;
  for (uint64_t i = 0; i < 60; ++i) {
    const double b = 0.6 + (i % 2 ? 0.08 : -0.08);  // the same water, measured noisily
    const auto c = at(i);
    const double r = lowlight_param(raw, b, &c), s = lowlight_param(smoothed, b, &c);
    if (i >= 20) {  // once the level has settled
      raw_change += std::abs(r - last_raw);
      smoothed_change += std::abs(s - last_smoothed);
    }
    last_raw = r;
    last_smoothed = s;
  }
  EXPECT_GT(raw_change, 0.0);
  EXPECT_LT(smoothed_change, 0.1 * raw_change);
}

TEST(FusionSmoothing, AStepInTheWaterIsFollowedWithinASecond) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"));
  Fusion raw(reg.get("fusion"), smoothing(0));
  const double before = lowlight_param(raw, 1.1, nullptr), after = lowlight_param(raw, 0.3, nullptr);
  uint64_t i = 0;
  for (; i < 40; ++i) {
    const auto c = at(i);
    lowlight_param(f, 1.1, &c);
  }
  double beta = 0;
  for (; i < 60; ++i) {  // one second of the darker water
    const auto c = at(i);
    beta = lowlight_param(f, 0.3, &c);
    if (i == 40) {
      EXPECT_LT(beta, before + 0.5 * (after - before)) << "no smoothing at all";
    }
  }
  EXPECT_GT(beta, before + 0.9 * (after - before));
}

TEST(FusionSmoothing, ANewRunStartsFromItsOwnFirstFrame) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"));
  Fusion raw(reg.get("fusion"), smoothing(0));
  for (uint64_t i = 0; i < 40; ++i) {
    const auto c = at(i, 1);
    lowlight_param(f, 1.1, &c);
  }
  const auto first = at(0, 2);
  EXPECT_DOUBLE_EQ(lowlight_param(f, 0.3, &first), lowlight_param(raw, 0.3, nullptr));
  // Nor does a call without a frame (a 1.0 host) smooth.
  EXPECT_DOUBLE_EQ(lowlight_param(f, 0.9, nullptr), lowlight_param(raw, 0.9, nullptr));
}

TEST(FusionSmoothing, AGridAtARoundingBoundaryDoesNotSwitchEveryFrame) {
  auto reg = builtins();
  Fusion f(reg.get("fusion"));
  Fusion raw(reg.get("fusion"), smoothing(0));
  // Brightness where the ramp's grid is 12.5: raw plans switch 12 / 13.
  const double boundary = 0.2 + (16.0 - 12.5) / 8.0 * (1.2 - 0.2);
  std::set<double> raw_grids, grids;
  for (uint64_t i = 0; i < 60; ++i) {
    const double b = boundary + (i % 2 ? 0.02 : -0.02);
    const auto c = at(i);
    raw_grids.insert(lowlight_param(raw, b, &c, "grid_cols"));
    const double grid = lowlight_param(f, b, &c, "grid_cols");
    if (i >= 5) grids.insert(grid);  // once the level has settled
  }
  EXPECT_EQ(raw_grids.size(), 2u);
  EXPECT_EQ(grids.size(), 1u);
}
