// The fusion plugin through the ABI: which plan for which frame, and plans
// whose parameters the real enhancers accept.
#include <gtest/gtest.h>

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
  for (double b : {1.5, 1.1, 0.7, 0.4, 0.2, 0.05}) {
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
  EXPECT_LT(param(f.plan(frame("lowlight", 1.5, 5.0)).stages(0).step(), "denoise_sigma"), 1.0);
  EXPECT_DOUBLE_EQ(last_beta, 0.03);
  auto bright = f.plan(frame("lowlight", 1.5, 5.0));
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
