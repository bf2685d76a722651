// A mission's slam { } onto aie::slam::Config (host/slam_settings): every key
// reaches its field, an unset key changes nothing, a bad value is refused with
// the file and line, and config/README.md documents every key.
#include "aie/slam_settings/slam_settings.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <sstream>

#include "aie/host/mission.hpp"

using aie::slam::Config;
using aie::slam_settings::apply;
using aie::slam_settings::check;
using aie::slam_settings::keys;

namespace {

// A file that exists, for the vocabulary key (the check wants one that does).
std::string shipped_vocabulary() { return std::string(AIE_SOURCE_DIR) + "/slam/place/vocabulary/orb_k10_L5.aievoc"; }

// Every key at a value other than the core's default, and the field it must set.
struct Expected {
  std::string key, value;
  std::function<bool(const Config&)> holds;
};

const std::vector<Expected>& every_key() {
  static const std::vector<Expected> all = {
      {"features", "1500", [](const Config& c) { return c.features == 1500; }},
      {"pyramid_levels", "6", [](const Config& c) { return c.levels == 6; }},
      {"scale_factor", "1.3", [](const Config& c) { return c.scale_factor == 1.3; }},
      {"ini_fast_threshold", "25", [](const Config& c) { return c.ini_fast == 25; }},
      {"min_fast_threshold", "9", [](const Config& c) { return c.min_fast == 9; }},
      {"init_feature_factor", "3", [](const Config& c) { return c.init_feature_factor == 3; }},
      {"init_min_parallax_deg", "1.25", [](const Config& c) { return c.init_min_parallax_deg == 1.25; }},
      {"init_min_parallax_deg_enhanced", "1.5",
       [](const Config& c) { return c.init_min_parallax_deg_enhanced == 1.5; }},
      {"final_ba_iterations", "0", [](const Config& c) { return c.final_ba_iterations == 0; }},
      {"final_ba_max_keyframes", "300", [](const Config& c) { return c.final_ba_max_keyframes == 300; }},
      {"coarse_start_parallax_power", "0", [](const Config& c) { return c.coarse_start_parallax_power == 0; }},
      {"init_all_levels_fallback", "false", [](const Config& c) { return !c.init_all_levels_fallback; }},
      {"pose_frames_before_init", "false", [](const Config& c) { return !c.pose_frames_before_init; }},
      {"init_min_features", "400", [](const Config& c) { return c.init_min_features == 400; }},
      {"init_min_matches", "120", [](const Config& c) { return c.init_min_matches == 120; }},
      {"init_ransac_iterations", "500", [](const Config& c) { return c.init_ransac_iterations == 500; }},
      {"init_min_triangulated", "80", [](const Config& c) { return c.init_min_triangulated == 80; }},
      {"init_max_window_s", "2.5", [](const Config& c) { return c.init_max_window_s == 2.5; }},
      {"min_tracked_inliers", "40", [](const Config& c) { return c.min_tracked_inliers == 40; }},
      {"max_frames_between_keyframes", "15", [](const Config& c) { return c.max_frames_between_keyframes == 15; }},
      {"keyframe_tracked_ratio", "0.9", [](const Config& c) { return c.keyframe_tracked_ratio == 0.9; }},
      {"busy_frames_after_keyframe", "4", [](const Config& c) { return c.busy_frames_after_keyframe == 4; }},
      {"keyframe_covered_ratio", "0", [](const Config& c) { return c.keyframe_covered_ratio == 0; }},
      {"busy_keyframe_queue", "2", [](const Config& c) { return c.busy_keyframe_queue == 2; }},
      {"revisit_keyframes", "0", [](const Config& c) { return c.revisit_keyframes == 0; }},
      {"revisit_distance", "2.5", [](const Config& c) { return c.revisit_distance == 2.5; }},
      {"revisit_max_angle_deg", "45", [](const Config& c) { return c.revisit_max_angle_deg == 45; }},
      {"local_ba_iterations", "7", [](const Config& c) { return c.local_ba_iterations == 7; }},
      {"local_ba_window", "10", [](const Config& c) { return c.local_ba_window == 10; }},
      {"relocalisation_window_s", "0", [](const Config& c) { return c.relocalisation_window_s == 0; }},
      {"relocalisation_min_inliers", "80", [](const Config& c) { return c.relocalisation_min_inliers == 80; }},
      {"vocabulary", "\"" + shipped_vocabulary() + "\"",
       [](const Config& c) { return c.vocabulary == shipped_vocabulary(); }},
      {"loop_closing", "false", [](const Config& c) { return !c.loop_closing; }},
      {"map_merging", "false", [](const Config& c) { return !c.map_merging; }},
      {"loop_global_ba", "false", [](const Config& c) { return !c.loop_global_ba; }},
      {"detect_map_collapse", "false", [](const Config& c) { return !c.detect_map_collapse; }},
      {"live_camera", "true", [](const Config& c) { return !c.wait_for_local_mapping; }},
      {"threaded_mapping", "false", [](const Config& c) { return !c.threaded; }},
      {"deterministic", "true", [](const Config& c) { return c.deterministic; }},
      {"seed", "42", [](const Config& c) { return c.seed == 42u; }},
  };
  return all;
}

// Every tuning field of a Config, as numbers, to compare two whole configs.
std::vector<double> every_field(const Config& c) {
  return {double(c.features), double(c.levels), c.scale_factor, double(c.ini_fast), double(c.min_fast),
          double(c.init_feature_factor), double(c.init_min_features), double(c.init_min_matches),
          double(c.init_all_levels_fallback), double(c.init_ransac_iterations), c.init_min_parallax_deg,
          c.init_min_parallax_deg_enhanced, double(c.init_min_triangulated), c.init_max_window_s,
          double(c.pose_frames_before_init), double(c.min_tracked_inliers), double(c.max_frames_between_keyframes),
          c.keyframe_tracked_ratio, double(c.busy_frames_after_keyframe), c.keyframe_covered_ratio,
          double(c.busy_keyframe_queue), double(c.wait_for_local_mapping), double(c.revisit_keyframes),
          c.revisit_distance, c.revisit_max_angle_deg, double(c.threaded), double(c.deterministic),
          double(c.seed), double(c.local_ba_iterations), double(c.local_ba_window), c.coarse_start_parallax_power,
          double(c.final_ba_iterations), double(c.final_ba_max_keyframes), c.relocalisation_window_s,
          double(c.relocalisation_min_inliers), double(c.vocabulary.size()), double(c.loop_closing),
          double(c.detect_map_collapse), double(c.map_merging), double(c.loop_global_ba)};
}

aie::host::Mission mission_with(const std::string& slam_lines) {
  return aie::host::parse_mission("name: \"m\"\nslam {\n" + slam_lines + "}\n", "m.pbtxt");
}

// What validate_mission says of a mission with these slam lines; "" when it passes.
std::string refusal(const std::string& slam_lines) {
  const auto registry = aie::host::PluginRegistry::discover({{}, false, false});
  try {
    aie::host::validate_mission(mission_with(slam_lines), registry);
  } catch (const aie::host::MissionError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SlamSettings, EveryKeyOfAMissionSetsItsConfigField) {
  std::string lines;
  for (const auto& e : every_key()) lines += "  " + e.key + ": " + e.value + "\n";
  const auto m = mission_with(lines);
  ASSERT_FALSE(check(m.config.slam())) << check(m.config.slam())->message;
  Config c;
  apply(m.config.slam(), c);
  for (const auto& e : every_key()) EXPECT_TRUE(e.holds(c)) << e.key << ": " << e.value;
  // Each key alone changes its own field, from the defaults.
  for (const auto& e : every_key()) {
    Config alone;
    ASSERT_FALSE(e.holds(alone)) << e.key << " is at the core's default already: the test cannot see it";
    apply(mission_with("  " + e.key + ": " + e.value + "\n").config.slam(), alone);
    EXPECT_TRUE(e.holds(alone)) << e.key;
  }
}

TEST(SlamSettings, AnUnsetKeyLeavesTheConfigAsItWas) {
  Config c;
  c.features = 1234;  // as a camera file's ORBextractor.nFeatures would
  c.seed = 7;
  Config expected = c;
  expected.init_feature_factor = 2;
  apply(mission_with("  init_feature_factor: 2\n").config.slam(), c);
  EXPECT_EQ(every_field(c), every_field(expected));
  apply(mission_with("").config.slam(), c);
  EXPECT_EQ(every_field(c), every_field(expected));
}

TEST(SlamSettings, EveryFieldOfTheSchemaIsAKeyWithPresence) {
  const auto* d = aie::v1::SlamSettings::descriptor();
  const auto table = keys();
  ASSERT_EQ(static_cast<size_t>(d->field_count()), table.size());
  ASSERT_EQ(every_key().size(), table.size());
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    EXPECT_TRUE(f->has_presence()) << f->name() << ": unset and 0 must differ";
    EXPECT_NE(std::find(table.begin(), table.end(), f->name()), table.end()) << f->name() << " sets no Config field";
  }
}

TEST(SlamSettings, TheMissionFormatDocumentsEveryKeyOnce) {
  std::ifstream f(std::string(AIE_SOURCE_DIR) + "/config/README.md");
  ASSERT_TRUE(f) << "config/README.md";
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string doc = ss.str();
  for (const auto& key : keys()) {
    const std::string row = "\n| `" + key + "` |";
    size_t n = 0;
    for (size_t at = doc.find(row); at != std::string::npos; at = doc.find(row, at + 1)) ++n;
    EXPECT_EQ(n, 1u) << key;
  }
}

TEST(SlamSettings, AValueOutsideItsRangeNamesTheFileLineAndKey) {
  EXPECT_EQ(refusal("  features: 1500\n  init_min_matches: 3\n"),
            "m.pbtxt:4:3: slam.init_min_matches = 3 is outside [8, 100000]");
  EXPECT_EQ(refusal("  revisit_max_angle_deg: 90\n"), "m.pbtxt:3:3: slam.revisit_max_angle_deg = 90 is outside [1, 89]");
  EXPECT_EQ(refusal("  keyframe_tracked_ratio: nan\n"),
            "m.pbtxt:3:3: slam.keyframe_tracked_ratio = nan is outside [0.01, 1]");
  // 0 is a value like any other, not "unset".
  EXPECT_EQ(refusal("  features: 0\n"), "m.pbtxt:3:3: slam.features = 0 is outside [100, 20000]");
  // Every number key has a range.
  for (const auto& e : every_key()) {
    if (e.value == "true" || e.value == "false" || e.key == "seed" || e.key == "vocabulary") continue;
    EXPECT_EQ(refusal("  " + e.key + ": -1000000\n").rfind("m.pbtxt:3:3: slam." + e.key + " = -1000000 is outside [", 0),
              0u)
        << e.key;
  }
}

TEST(SlamSettings, TheRelocalisationKeysKeepToWhatTheCoreTakes) {
  // 0 turns relocalisation off: a value, not a refusal.
  EXPECT_EQ(refusal("  relocalisation_window_s: 0\n"), "");
  EXPECT_EQ(refusal("  relocalisation_window_s: 60\n"), "");
  EXPECT_EQ(refusal("  relocalisation_window_s: -0.5\n"),
            "m.pbtxt:3:3: slam.relocalisation_window_s = -0.5 is outside [0, 60]");
  EXPECT_EQ(refusal("  relocalisation_window_s: 61\n"), "m.pbtxt:3:3: slam.relocalisation_window_s = 61 is outside [0, 60]");
  // The core throws below 10 inliers.
  EXPECT_EQ(refusal("  relocalisation_min_inliers: 10\n"), "");
  EXPECT_EQ(refusal("  relocalisation_min_inliers: 9\n"),
            "m.pbtxt:3:3: slam.relocalisation_min_inliers = 9 is outside [10, 100000]");
}

TEST(SlamSettings, AVocabularyThatIsNotAFileIsRefusedAtItsLine) {
  // Empty is the shipped vocabulary, as unset.
  EXPECT_EQ(refusal("  vocabulary: \"\"\n"), "");
  Config c;
  apply(mission_with("  vocabulary: \"\"\n").config.slam(), c);
  EXPECT_EQ(c.vocabulary, "");
  EXPECT_EQ(refusal("  vocabulary: \"" + shipped_vocabulary() + "\"\n"), "");
  EXPECT_EQ(refusal("  features: 1500\n  vocabulary: \"no/such.aievoc\"\n"),
            "m.pbtxt:4:3: slam.vocabulary: no such file: ./no/such.aievoc");  // from the mission's folder
  // A folder is no vocabulary either.
  EXPECT_EQ(refusal("  vocabulary: \"" + std::string(AIE_SOURCE_DIR) + "\"\n"),
            "m.pbtxt:3:3: slam.vocabulary: not a file: " + std::string(AIE_SOURCE_DIR));
}

TEST(SlamSettings, KeysThatBoundEachOtherAreCheckedTogether) {
  EXPECT_EQ(refusal("  ini_fast_threshold: 10\n  min_fast_threshold: 12\n"),
            "m.pbtxt:4:3: slam.min_fast_threshold must not exceed slam.ini_fast_threshold");
  // Against the core's default of the other key, too (100 each).
  const std::string too_many = refusal("  init_min_matches: 200\n");
  EXPECT_EQ(too_many.rfind("m.pbtxt:3:3: slam.init_min_features (100) must not be below slam.init_min_matches (200)", 0),
            0u)
      << too_many;
  EXPECT_EQ(refusal("  init_min_features: 50\n").rfind("m.pbtxt:3:3: slam.init_min_features (50)", 0), 0u);
  EXPECT_EQ(refusal("  init_min_features: 300\n  init_min_matches: 200\n"), "");
}

TEST(SlamSettings, AValueOfTheWrongTypeIsAParseErrorAtItsPlace) {
  try {
    mission_with("  local_ba_window: 2.5\n");
    ADD_FAILURE() << "a fraction was taken for an integer";
  } catch (const aie::host::MissionError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("m.pbtxt:3:", 0), 0u) << e.what();
  }
}

TEST(SlamSettings, TheShippedMissionsPassTheCheck) {
  for (const char* name : {"default", "paper", "baseline", "clahe_only", "dcp_only"}) {
    const auto m = aie::host::load_mission(std::string(AIE_SOURCE_DIR) + "/config/missions/" + name + ".pbtxt");
    const auto problem = check(m.config.slam());
    EXPECT_FALSE(problem) << name << ": " << problem->message;
  }
}
