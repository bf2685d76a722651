// Mission files: parse errors and validation errors carry file:line:column.
#include <gtest/gtest.h>

#include <boost/filesystem.hpp>

#include "aie/host/mission.hpp"
#include "test_helpers.hpp"

using namespace aie::host;
using aie::test::TempDir;

namespace {

std::string error_of(const std::string& text, const PluginRegistry* reg = nullptr) {
  try {
    auto m = parse_mission(text, "m.pbtxt");
    if (reg) validate_mission(m, *reg);
  } catch (const MissionError& e) {
    return e.what();
  }
  return "";
}

// The mission `text` is refused with an error containing `expected`.
void expect_refused(const std::string& text, const std::string& expected, const PluginRegistry& reg) {
  const std::string error = error_of(text, &reg);
  EXPECT_NE(error.find(expected), std::string::npos) << "mission:\n" << text << "error: " << error;
}

PluginRegistry fixtures() { return PluginRegistry::discover({{AIE_FIXTURE_DIR}, false, false}); }

const char* kGood = R"(name: "test"
enhancers {
  plugin: "test_invert"
  params { name: "amount" number: 0.5 }
}
fixed_plan {
  stages { step { plugin: "test_invert" } }
}
)";

}  // namespace

TEST(Mission, ParsesAndRecordsFieldLocations) {
  auto m = parse_mission(kGood, "m.pbtxt");
  EXPECT_EQ(m.config.name(), "test");
  ASSERT_EQ(m.config.enhancers_size(), 1);
  EXPECT_EQ(m.where("enhancers[0].params[0]"), "m.pbtxt:4:3: ");
  EXPECT_EQ(m.where("fixed_plan.stages[0].step.plugin"), "m.pbtxt:7:19: ");
  EXPECT_NO_THROW(validate_mission(m, fixtures()));
}

TEST(Mission, SyntaxErrorsCarryLineAndColumn) {
  const std::string msg = error_of("name: \"x\"\n\nenhancers {\n  plugin: \"a\"\n  colour: 3\n}\n");
  EXPECT_NE(msg.find("m.pbtxt:5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("colour"), std::string::npos) << msg;
  const std::string msg2 = error_of("slam { features: \"many\" }\n");
  EXPECT_NE(msg2.find("m.pbtxt:1:"), std::string::npos) << msg2;
}

TEST(Mission, UnknownPluginIsReportedWithItsLineAndTheAvailableOnes) {
  auto reg = fixtures();
  const std::string msg = error_of("name: \"x\"\nenhancers {\n  plugin: \"sharpen\"\n}\n", &reg);
  EXPECT_NE(msg.find("m.pbtxt:3:3: enhancers[0].plugin: plugin 'sharpen' not found"), std::string::npos) << msg;
  EXPECT_NE(msg.find("available: test_classifier, test_fusion, test_invert"), std::string::npos) << msg;
}

TEST(Mission, OutOfRangeOrUnknownParameterIsRefusedBeforeAnyFrame) {
  auto reg = fixtures();
  std::string msg = error_of(
      "enhancers {\n  plugin: \"test_invert\"\n  params {\n    name: \"amount\" number: 3\n  }\n}\n", &reg);
  EXPECT_NE(msg.find("m.pbtxt:3:3: test_invert: parameter 'amount' = 3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'amount' = 3 is outside its range [0, 1]"), std::string::npos) << msg;
  msg = error_of("enhancers {\n  plugin: \"test_invert\"\n  params { name: \"gain\" number: 3 }\n}\n", &reg);
  EXPECT_NE(msg.find("unknown parameter 'gain' (known: amount, log_calls, throw_after)"), std::string::npos) << msg;
  msg = error_of("enhancers {\n  plugin: \"test_invert\"\n  params { name: \"amount\" text: \"lots\" }\n}\n", &reg);
  EXPECT_NE(msg.find("wants a number"), std::string::npos) << msg;
}

TEST(Mission, AKindThatDoesNotFitItsSlotIsRefused) {
  auto reg = fixtures();
  const std::string msg = error_of(
      "classifier { plugin: \"test_invert\" }\nfusion { plugin: \"test_fusion\" }\n", &reg);
  EXPECT_NE(msg.find("m.pbtxt:1:14: classifier.plugin"), std::string::npos) << msg;
  EXPECT_NE(msg.find("is an enhancer, but it is used as the classifier, which needs a classifier"), std::string::npos) << msg;
}

TEST(Mission, StructuralMistakesAreRefused) {
  auto reg = fixtures();
  EXPECT_NE(error_of("classifier { plugin: \"test_classifier\" }\n", &reg).find("needs both a classifier and a fusion"),
            std::string::npos);
  expect_refused("fixed_plan { stages { step { plugin: \"test_invert\" } } }\n",
                 "m.pbtxt:1:30: fixed_plan.stages[0].step.plugin: 'test_invert' is not one of the mission's enhancers", reg);
  expect_refused("slam {\n  features: 5\n}\n",
                 "m.pbtxt:2:3: slam.features = 5 is outside [100, 20000]", reg);
  expect_refused("slam {\n  features: 1000\n  init_feature_factor: 12\n}\n",
                 "m.pbtxt:3:3: slam.init_feature_factor = 12 is outside [1, 8]", reg);
  expect_refused("slam {\n  init_min_parallax_deg: -1\n}\n",
                 "m.pbtxt:2:3: slam.init_min_parallax_deg = -1 is outside [0.1, 10]", reg);
  expect_refused("slam {\n  init_min_parallax_deg_enhanced: 20\n}\n",
                 "m.pbtxt:2:3: slam.init_min_parallax_deg_enhanced = 20 is outside [0.1, 10]", reg);
  expect_refused("slam {\n  final_ba_iterations: -1\n}\n",
                 "m.pbtxt:2:3: slam.final_ba_iterations = -1 is outside [0, 200]", reg);
  expect_refused("slam {\n  final_ba_max_keyframes: 2\n}\n",
                 "m.pbtxt:2:3: slam.final_ba_max_keyframes = 2 is outside [3, 1e+06]", reg);
  expect_refused("slam {\n  coarse_start_parallax_power: 5\n}\n",
                 "m.pbtxt:2:3: slam.coarse_start_parallax_power = 5 is outside [0, 4]", reg);
  expect_refused("slam {\n  coarse_start_parallax_power: nan\n}\n",
                 "m.pbtxt:2:3: slam.coarse_start_parallax_power = nan is outside [0, 4]", reg);
  EXPECT_NE(error_of("camera: \"nowhere/camera.yaml\"\n", &reg).find("m.pbtxt:1:1: camera: file not found"),
            std::string::npos);
}

TEST(Mission, ARelativeVocabularyIsTheMissionFoldersAsTheCameraIs) {
  const auto m = parse_mission("camera: \"cam.yaml\"\nslam { vocabulary: \"voc/orb.aievoc\" }\n", "/missions/reef/m.pbtxt");
  EXPECT_EQ(m.camera_path(), "/missions/reef/cam.yaml");
  EXPECT_EQ(m.config.slam().vocabulary(), "/missions/reef/voc/orb.aievoc");
  const auto absolute = parse_mission("slam { vocabulary: \"/data/orb.aievoc\" }\n", "/missions/reef/m.pbtxt");
  EXPECT_EQ(absolute.config.slam().vocabulary(), "/data/orb.aievoc");
  // Unset stays unset: the core's shipped vocabulary.
  EXPECT_FALSE(parse_mission("slam { features: 1000 }\n", "/missions/reef/m.pbtxt").config.slam().has_vocabulary());
}

TEST(Mission, MissingFileIsReportedWithItsPath) {
  try {
    load_mission("/nonexistent/mission.pbtxt");
    FAIL();
  } catch (const MissionError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/mission.pbtxt: mission file not found"), std::string::npos);
  }
}

TEST(Mission, ShippedMissionsParseAndResolveByName) {
  for (const char* name : {"default", "paper", "baseline", "clahe_only", "dcp_only"}) {
    SCOPED_TRACE(name);
    const std::string path = resolve_mission_path(name);
    EXPECT_NE(path.find(std::string("config/missions/") + name + ".pbtxt"), std::string::npos) << path;
    auto m = load_mission(name);
    EXPECT_EQ(m.config.name(), name);
    // The shipped missions leave the camera to --camera or the dataset.
    EXPECT_TRUE(m.camera_path().empty());
  }
}
