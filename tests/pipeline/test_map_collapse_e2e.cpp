// A collapsing map is detected and left for a new one (slam/README.md, "Map
// collapse"), end to end through aie run on simulated sequences: frames.csv
// flags the frame, metrics.json lists the event, and the frames after it are
// in a new map; clear water raises nothing.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "aie/pipeline/run.hpp"
#include "aie/sim/simulate.hpp"

namespace fs = boost::filesystem;
using Json = nlohmann::json;

namespace {

// Removed when the test process ends (CTest runs each test in its own process).
struct WorkDir {
  fs::path path = fs::temp_directory_path() / fs::unique_path("aie-collapse-e2e-%%%%-%%%%");
  WorkDir() { fs::create_directories(path); }
  ~WorkDir() {
    boost::system::error_code ec;
    fs::remove_all(path, ec);
  }
};

fs::path work_dir() {
  static const WorkDir dir;
  return dir.path;
}

fs::path simulated(const std::string& name, const std::string& condition, int frames, uint64_t seed) {
  aie::sim::SimulateOptions o;
  o.out_dir = (work_dir() / name).string();
  o.condition = condition;
  o.trajectory.frames = frames;
  o.seed = seed;
  aie::sim::simulate_sequence(o);
  return fs::path(o.out_dir);
}

std::string mission_with_slam(const std::string& name, const std::string& slam) {
  const fs::path path = work_dir() / (name + ".pbtxt");
  std::ofstream(path.string()) << "name: \"" << name << "\"\nslam { " << slam << " }\n";
  return path.string();
}

aie::pipeline::RunSummary run(const fs::path& dataset, const std::string& out, const std::string& mission) {
  aie::pipeline::RunOptions o;
  o.mission = mission;
  o.dataset = dataset.string();
  o.out_dir = (work_dir() / out).string();
  o.deterministic = true;
  o.quiet = true;
  return aie::pipeline::run(o);
}

struct Row {
  int index = 0;
  int map = -1;
  int collapse = 0;
};

// frames.csv's index, map and collapse columns.
std::vector<Row> frames_csv(const std::string& out) {
  std::ifstream csv((work_dir() / out / "frames.csv").string());
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> names;
  {
    std::stringstream ss(line);
    for (std::string n; std::getline(ss, n, ',');) names.push_back(n);
  }
  const auto column = [&](const std::string& n) {
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == n) return i;
    ADD_FAILURE() << "no column " << n;
    return size_t{0};
  };
  const size_t map = column("map"), collapse = column("collapse");
  std::vector<Row> rows;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string v; std::getline(ss, v, ',');) f.push_back(v);
    if (!line.empty() && line.back() == ',') f.emplace_back();  // an empty last field (no measurement)
    if (f.size() != names.size()) continue;  // a quoted field with a comma: not in these runs
    rows.push_back({std::stoi(f[0]), std::stoi(f[map]), std::stoi(f[collapse])});
  }
  return rows;
}

// The darkest water with 2000 features: a map started at 4.2 s shrinks to
// 0.03x its scale within 11 s (292 mm ATE over its 226 frames in a 400-frame
// run) as noisy short baselines triangulate its new points too close. The
// monitor leaves it at 6.55 s, when its points have come 2x closer than the
// camera moved.
TEST(MapCollapseE2E, TheDarkestWaterCollapseIsFlaggedAndANewMapStarts) {
  const fs::path dark = simulated("darkest_seed5", "lowlight_C", 160, 5);
  const auto s = run(dark, "collapse", mission_with_slam("f2000", "features: 2000"));
  const Json m = Json::parse(s.metrics_json);
  ASSERT_GE(m.value("collapses", 0), 1) << s.metrics_json;
  const Json& event = m["collapse_events"][0];
  EXPECT_EQ(event.value("reason", ""), "scale_shrink");
  EXPECT_LT(event.value("depth_ratio", 1.0), 0.8) << "the map had shrunk";

  const std::vector<Row> rows = frames_csv("collapse");
  ASSERT_EQ(rows.size(), 160u);
  int flagged = -1;
  for (const Row& r : rows)
    if (r.collapse) {
      EXPECT_EQ(flagged, -1) << "one frame flags the collapse";
      flagged = r.index;
      EXPECT_EQ(r.map, event.value("map_id", -2)) << "the flagged frame is still posed in the old map";
    }
  ASSERT_GE(flagged, 0);
  int new_map = -1;
  for (const Row& r : rows)
    if (r.index > flagged && r.map >= 0) {
      EXPECT_NE(r.map, event.value("map_id", -2)) << "frame " << r.index << " is back in the collapsed map";
      new_map = r.map;
    }
  EXPECT_GT(new_map, event.value("map_id", -2)) << "a new map started after the collapse";

  // Off, the same run tracks on in the shrinking map.
  const auto off = run(dark, "collapse_off", mission_with_slam("f2000_off", "features: 2000 detect_map_collapse: false"));
  const Json mo = Json::parse(off.metrics_json);
  EXPECT_EQ(mo.value("collapses", -1), 0) << off.metrics_json;
  EXPECT_FALSE(mo.value("detect_map_collapse", true));
  for (const Row& r : frames_csv("collapse_off")) EXPECT_EQ(r.collapse, 0) << r.index;
}

// Clear water: nothing is flagged over a whole pool loop, and it stays one map.
TEST(MapCollapseE2E, AClearWaterLoopRaisesNone) {
  const fs::path clear = simulated("clear_seed1", "normal", 200, 1);
  const auto s = run(clear, "clear", "baseline");
  const Json m = Json::parse(s.metrics_json);
  EXPECT_TRUE(m.value("detect_map_collapse", false));
  EXPECT_EQ(m.value("collapses", -1), 0) << s.metrics_json;
  EXPECT_EQ(m.value("maps", 0), 1) << s.metrics_json;
  for (const Row& r : frames_csv("clear")) EXPECT_EQ(r.collapse, 0) << r.index;
}

}  // namespace
