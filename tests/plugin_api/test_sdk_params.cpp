// The SDK's parameter validation, shared by plugins and the host.
#include <gtest/gtest.h>

#include "aie/sdk/params.hpp"

using aie::sdk::ParamError;
using aie::sdk::Params;

namespace {

std::vector<aie::v1::ParamSpec> specs() {
  return {aie::sdk::number_param("omega", 0.95, 0.5, 1.0, "haze kept"),
          aie::sdk::integer_param("grid", 8, 8, 16, "tiles per side"),
          aie::sdk::flag_param("refine", true, "guided filter"),
          aie::sdk::text_param("mode", "serial", {"serial", "parallel"}, "chain")};
}

aie::v1::ParamSet set(const std::string& name, double number) {
  aie::v1::ParamSet ps;
  auto* p = ps.add_params();
  p->set_name(name);
  p->set_number(number);
  return ps;
}

}  // namespace

TEST(SdkParams, DefaultsThenOverrides) {
  Params p(specs(), {});
  EXPECT_DOUBLE_EQ(p.number("omega"), 0.95);
  EXPECT_EQ(p.integer("grid"), 8);
  EXPECT_TRUE(p.flag("refine"));
  EXPECT_EQ(p.text("mode"), "serial");
  p.apply(set("omega", 0.8));
  EXPECT_DOUBLE_EQ(p.number("omega"), 0.8);
  // A whole number given for an integer parameter is accepted.
  p.apply(set("grid", 12));
  EXPECT_EQ(p.integer("grid"), 12);
}

TEST(SdkParams, RefusesWithTheParameterNamed) {
  try {
    Params p(specs(), set("omega", 1.5), "dcp_uti");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.kind, ParamError::Kind::Range);
    EXPECT_EQ(e.param, "omega");
    EXPECT_STREQ(e.what(), "dcp_uti: parameter 'omega' = 1.5 is outside its range [0.5, 1]");
  }
  try {
    Params p(specs(), set("grid", 9.5));
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.kind, ParamError::Kind::Type);
  }
  try {
    Params p(specs(), set("omgea", 0.9));
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.kind, ParamError::Kind::Unknown);
    EXPECT_NE(std::string(e.what()).find("known: grid, mode, omega, refine"), std::string::npos) << e.what();
  }
  aie::v1::ParamSet bad_choice;
  auto* c = bad_choice.add_params();
  c->set_name("mode");
  c->set_text("diagonal");
  EXPECT_THROW(Params(specs(), bad_choice), ParamError);
  EXPECT_THROW(Params(specs(), set("omega", std::nan(""))), ParamError);
}
