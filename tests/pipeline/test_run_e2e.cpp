// aie run end to end on simulated sequences: outputs in the field's formats,
// the same trajectory twice in deterministic mode, and clear endings for
// sequences without ground truth, with a bad frame, or that never initialise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aie/camera/pinhole_camera.hpp"
#include "aie/eval/evaluate.hpp"
#include "aie/eval/trajectory.hpp"
#include "aie/pipeline/run.hpp"
#include "aie/sim/simulate.hpp"
#include "run_support.hpp"

namespace fs = boost::filesystem;
using aie::pipeline::RunOptions;
using Json = nlohmann::json;

namespace {

fs::path work_dir() {
  static const aie::test::WorkDir dir("aie-run-e2e");
  return dir.path;
}

// A short loop in the given water, rendered into the work folder.
fs::path simulated(const std::string& name, const std::string& condition, int frames, uint64_t seed) {
  return aie::test::simulated(work_dir() / name, condition, frames, seed);
}

// One normal-water loop, rendered once for all tests.
const fs::path& normal_sequence() {
  static const fs::path seq = simulated("normal", "normal", 100, 5);
  return seq;
}

// The normal loop's images and camera under `name`, without its ground truth.
fs::path copy_without_groundtruth(const std::string& name) {
  const fs::path seq = work_dir() / name;
  fs::create_directories(seq / "rgb");
  for (const char* f : {"rgb.txt", "camera.yaml"}) fs::copy_file(normal_sequence() / f, seq / f);
  for (fs::directory_iterator it(normal_sequence() / "rgb"), end; it != end; ++it)
    fs::copy_file(it->path(), seq / "rgb" / it->path().filename());
  return seq;
}

using aie::test::slurp;

// A run's metrics.json (throws, failing the test, when it is not JSON).
Json metrics_of(const std::string& out_dir) { return Json::parse(slurp(fs::path(out_dir) / "metrics.json")); }

// The two-view failures by reason, as metrics.json gives them.
Json init_failures(const aie::pipeline::RunSummary& s) {
  return Json::parse(s.metrics_json).value("init_failures", Json::object());
}

RunOptions options(const fs::path& dataset, const std::string& out, const std::string& mission = "baseline") {
  return aie::test::deterministic_run(dataset, work_dir() / out, mission, {AIE_PLUGIN_DIR});
}

// Writes a mission named `name` with the given slam settings; returns its path.
std::string mission_with_slam(const std::string& name, const std::string& slam) {
  const fs::path path = work_dir() / (name + ".pbtxt");
  std::ofstream(path.string()) << "name: \"" << name << "\"\nslam { " << slam << " }\n";
  return path.string();
}

// The same, behind the default mission's adaptive chain.
std::string default_chain_with_slam(const std::string& name, const std::string& slam) {
  const fs::path path = work_dir() / (name + ".pbtxt");
  std::ofstream(path.string()) << "name: \"" << name
                               << "\"\nclassifier { plugin: \"aquavisnet\" }\nfusion { plugin: \"fusion\" }\n"
                                  "enhancers { plugin: \"clahe_sub\" }\nenhancers { plugin: \"dcp_uti\" }\nslam { "
                               << slam << " }\n";
  return path.string();
}

}  // namespace

TEST(RunE2E, BaselineWritesEveryOutputAndTracksTheLoop) {
  const auto o = options(normal_sequence(), "baseline");
  const auto s = aie::pipeline::run(o);
  EXPECT_EQ(s.frames_total, 100);
  EXPECT_GE(s.init_time_s, 0.0);
  EXPECT_LE(s.init_time_s, 1.5);
  EXPECT_GE(s.frames_tracked, 85);
  ASSERT_TRUE(s.has_ate);
  EXPECT_LT(s.ate.ate.rms, 0.01 * s.distance_travelled_m) << "ATE RMS " << s.ate.ate.rms;
  // Clear water: the scale holds and the two-view start is close to the truth.
  EXPECT_NEAR(s.ate.scale_drift, 1.0, 0.2);
  ASSERT_TRUE(s.has_init_error);
  EXPECT_LT(s.init_error.rotation_deg, 0.5);
  EXPECT_LT(s.init_error.direction_deg, 5.0);

  const fs::path out(o.out_dir);
  for (const char* f : {"trajectory.txt", "keyframes.txt", "metrics.json", "frames.csv", "map.ply"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  // TUM trajectory readable by the evaluator (and so by evo).
  const auto traj = aie::eval::read_tum((out / "trajectory.txt").string());
  EXPECT_GE(static_cast<int>(traj.size()), s.frames_tracked);  // and the first keyframe of the initialisation
  EXPECT_LE(static_cast<int>(traj.size()), s.frames_tracked + 1);
  const Json metrics = metrics_of(o.out_dir);
  EXPECT_EQ(metrics.value("frames_total", -1), 100) << metrics;
  EXPECT_EQ(metrics.value("maps", -1), 1) << metrics;
  for (const char* key : {"frames_tracked", "init_time_s", "tracking_duration_s", "keyframes", "map_points", "fps",
                          "peak_rss_mb", "ate_rms", "ate_mean", "scale_drift", "init_rotation_error_deg",
                          "init_direction_error_deg", "loops_closed", "loops_refused", "loop_closing_s", "global_bas",
                          "global_bas_aborted", "global_ba_s", "merges", "merges_refused"})
    EXPECT_TRUE(metrics.contains(key) && metrics[key].is_number()) << key << " in " << metrics;
  // The loop thread's settings as the run used them: both on by default.
  EXPECT_TRUE(metrics.value("loop_global_ba", false)) << metrics;
  EXPECT_TRUE(metrics.value("map_merging", false)) << metrics;
  for (const char* key : {"loop_events", "global_ba_events", "merge_events"})
    EXPECT_TRUE(metrics.contains(key) && metrics[key].is_array()) << key << " in " << metrics;
  // frames.csv: a header and one row per frame.
  std::ifstream csv((out / "frames.csv").string());
  std::string line;
  int rows = -1;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 100);
  // map.ply: the header's vertex count is the map's point count.
  EXPECT_NE(slurp(out / "map.ply").find("element vertex " + std::to_string(s.map_points) + "\n"), std::string::npos);
}

// The features column of frames.csv for the first frame (before initialisation).
int first_frame_features(const fs::path& out_dir) {
  std::ifstream csv((out_dir / "frames.csv").string());
  std::string header, row, cell;
  std::getline(csv, header);
  std::getline(csv, row);
  std::stringstream cells(row);
  for (int column = 0; column <= 6; ++column) std::getline(cells, cell, ',');  // index,...,slam_ms,features
  return std::stoi(cell);
}

TEST(RunE2E, TheMissionsInitFeatureFactorReachesTheInitialiser) {
  const fs::path mission = work_dir() / "init_factor.pbtxt";
  std::ofstream(mission.string()) << "name: \"init_factor\"\nslam { features: 500 init_feature_factor: 1 }\n"
                                  << "outputs { frames_csv: true }\n";
  auto one = options(normal_sequence(), "factor1", mission.string());
  one.max_frames = 2;
  aie::pipeline::run(one);
  auto three = options(normal_sequence(), "factor3_default");
  three.max_frames = 2;
  aie::pipeline::run(three);  // baseline: 1000 features, the default factor 3
  EXPECT_LE(first_frame_features(one.out_dir), 500);
  EXPECT_GT(first_frame_features(three.out_dir), 2000);
}

// The normal loop's camera.yaml with ORB-SLAM3 settings keys appended, as a
// --camera file.
std::string camera_with(const std::string& name, const std::string& keys) {
  const fs::path path = work_dir() / (name + ".yaml");
  std::ofstream(path.string()) << slurp(normal_sequence() / "camera.yaml") << keys;
  return path.string();
}

// The features column of frames.csv's last row.
int last_frame_features(const fs::path& out_dir) {
  std::ifstream csv((out_dir / "frames.csv").string());
  std::string line, last, cell;
  while (std::getline(csv, line))
    if (!line.empty()) last = line;
  std::stringstream cells(last);
  for (int column = 0; column <= 6; ++column) std::getline(cells, cell, ',');
  return std::stoi(cell);
}

// An ORB-SLAM3 settings file configures the ORB extractor as it did in
// ORB-SLAM3; a mission that sets a value overrides the file's, and metrics.json
// says what was used.
TEST(RunE2E, TheCameraFilesOrbExtractorKeysApplyUnlessTheMissionSetsThem) {
  const std::string camera = camera_with("orb_keys", "ORBextractor.nFeatures: 600\nORBextractor.nLevels: 6\n");
  auto from_file = options(normal_sequence(), "orb_from_file");
  from_file.camera = camera;
  auto from_mission = options(normal_sequence(), "orb_from_mission", mission_with_slam("orb800", "features: 800"));
  from_mission.camera = camera;
  from_mission.quiet = false;  // the override is said on stderr
  auto plain = options(normal_sequence(), "orb_plain");
  from_file.max_frames = from_mission.max_frames = plain.max_frames = 20;
  const auto a = aie::pipeline::run(from_file);
  testing::internal::CaptureStderr();
  const auto b = aie::pipeline::run(from_mission);
  const std::string said = testing::internal::GetCapturedStderr();
  const auto c = aie::pipeline::run(plain);
  EXPECT_NE(said.find("mission slam.features 800 overrides ORBextractor.nFeatures 600 in " + camera), std::string::npos)
      << said;
  ASSERT_GE(a.init_time_s, 0.0);
  ASSERT_GE(b.init_time_s, 0.0);
  // Tracking frames extract the configured count (the quadtree keeps at most that many).
  EXPECT_LE(last_frame_features(from_file.out_dir), 600);
  EXPECT_GT(last_frame_features(from_file.out_dir), 450);
  EXPECT_LE(last_frame_features(from_mission.out_dir), 800);
  EXPECT_GT(last_frame_features(from_mission.out_dir), 650);
  EXPECT_GT(last_frame_features(plain.out_dir), 850);
  for (const auto& [summary, features, levels] : {std::tuple{&a, 600, 6}, std::tuple{&b, 800, 6}, std::tuple{&c, 1000, 8}}) {
    const Json orb = Json::parse(summary->metrics_json).at("orb");
    EXPECT_EQ(orb.value("features", -1), features) << summary->metrics_json;
    EXPECT_EQ(orb.value("levels", -1), levels) << summary->metrics_json;
  }
}

// Camera.newWidth / newHeight: the SLAM tracks frames resized to that size
// with the calibration scaled to them, as ORB-SLAM3 does.
TEST(RunE2E, CameraNewWidthAndHeightResizeTheFramesForTheSlam) {
  auto o = options(normal_sequence(), "resized");
  o.camera = camera_with("resize_keys", "Camera.newWidth: 480\nCamera.newHeight: 360\n");
  const auto s = aie::pipeline::run(o);
  EXPECT_EQ(Json::parse(s.metrics_json).value("slam_image_size", Json()), Json::array({480, 360})) << s.metrics_json;
  EXPECT_GE(s.frames_tracked, 85);
  ASSERT_TRUE(s.has_ate);
  EXPECT_LT(s.ate.ate.rms, 0.01 * s.distance_travelled_m) << "ATE RMS " << s.ate.ate.rms;
  ASSERT_TRUE(s.has_init_error);
  EXPECT_LT(s.init_error.direction_deg, 5.0);
}

// A camera file that calibrates another size than the frames': resizing would
// hide it, so the run stops naming the frame and the file.
TEST(RunE2E, AResizeFromAnotherSizeThanTheFramesStopsTheRun) {
  auto o = options(normal_sequence(), "resize_wrong_size");
  std::string yaml = slurp(normal_sequence() / "camera.yaml");
  yaml.replace(yaml.find("Camera.width: 640"), 17, "Camera.width: 752");
  const fs::path path = work_dir() / "wrong_size.yaml";
  std::ofstream(path.string()) << yaml << "Camera.newWidth: 600\n";
  o.camera = path.string();
  try {
    aie::pipeline::run(o);
    FAIL() << "640x480 frames were resized as if 752x480";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("the frame is 640x480 but " + path.string() + " calibrates 752x480"),
              std::string::npos)
        << e.what();
  }
}

TEST(RunE2E, ABadOrbExtractorValueInTheCameraFileStopsTheRunNamingIt) {
  auto o = options(normal_sequence(), "orb_bad");
  o.camera = camera_with("orb_bad", "ORBextractor.nFeatures: 20\n");
  try {
    aie::pipeline::run(o);
    FAIL() << "a camera file with 20 features was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("orb_bad.yaml: key 'ORBextractor.nFeatures' is 20"), std::string::npos)
        << e.what();
  }
}

// A parallax no 20-frame stretch of the loop reaches (10 deg) refuses every
// two-view attempt for low parallax; the default initialises.
TEST(RunE2E, TheMissionsInitParallaxReachesTheInitialiser) {
  const std::string mission = mission_with_slam("init_parallax", "init_min_parallax_deg: 10");
  auto strict = options(normal_sequence(), "parallax10", mission);
  auto plain = options(normal_sequence(), "parallax_default");
  strict.max_frames = plain.max_frames = 20;
  const auto strict_summary = aie::pipeline::run(strict);
  const auto plain_summary = aie::pipeline::run(plain);
  EXPECT_EQ(strict_summary.init_time_s, -1.0);
  EXPECT_TRUE(init_failures(strict_summary).contains("low_parallax")) << strict_summary.metrics_json;
  EXPECT_GE(plain_summary.init_time_s, 0.0);
}

// init_min_parallax_deg_enhanced holds only for pairs the chain enhanced: a
// parallax no 20-frame stretch reaches (10 deg) refuses every start of a
// SUB-CLAHE-only run (1.5 deg holds, and metrics.json says so), and changes
// nothing where no enhancer ran.
TEST(RunE2E, TheEnhancedParallaxHoldsOnlyForEnhancedFrames) {
  const std::string strict_slam = "init_min_parallax_deg: 1.0 init_min_parallax_deg_enhanced: 10";
  const fs::path clahe_strict = work_dir() / "clahe_strict.pbtxt";
  const fs::path clahe_plain = work_dir() / "clahe_plain.pbtxt";
  for (const auto& [path, slam] : {std::pair<fs::path, std::string>{clahe_strict, strict_slam},
                                   std::pair<fs::path, std::string>{clahe_plain, "init_min_parallax_deg: 1.0 init_min_parallax_deg_enhanced: 1.5"}})
    std::ofstream(path.string()) << "name: \"clahe\"\nenhancers { plugin: \"clahe_sub\" }\n"
                                 << "fixed_plan { stages { step { plugin: \"clahe_sub\" } } }\nslam { " << slam << " }\n";
  auto enhanced_strict = options(normal_sequence(), "enh_strict", clahe_strict.string());
  auto enhanced_plain = options(normal_sequence(), "enh_plain", clahe_plain.string());
  auto raw_strict = options(normal_sequence(), "raw_strict", mission_with_slam("raw_strict", strict_slam));
  enhanced_strict.max_frames = enhanced_plain.max_frames = raw_strict.max_frames = 20;
  const auto a = aie::pipeline::run(enhanced_strict);
  const auto b = aie::pipeline::run(enhanced_plain);
  const auto c = aie::pipeline::run(raw_strict);
  EXPECT_EQ(a.init_time_s, -1.0);
  EXPECT_TRUE(init_failures(a).contains("low_parallax")) << a.metrics_json;
  EXPECT_GE(b.init_time_s, 0.0);
  EXPECT_EQ(Json::parse(b.metrics_json).value("init_min_parallax_deg", 0.0), 1.5) << b.metrics_json;
  EXPECT_GE(c.init_time_s, 0.0);
  EXPECT_EQ(Json::parse(c.metrics_json).value("init_min_parallax_deg", 0.0), 1.0) << c.metrics_json;
}

// The run ends with a BA over the whole map unless the mission turns it off;
// metrics.json says how many iterations ran and what it took.
TEST(RunE2E, TheMissionsFinalBaSettingReachesTheSystem) {
  const std::string mission = mission_with_slam("no_final_ba", "final_ba_iterations: 0");
  auto off = options(normal_sequence(), "final_ba_off", mission);
  auto on = options(normal_sequence(), "final_ba_default");
  off.max_frames = on.max_frames = 30;
  aie::pipeline::run(off);
  const auto on_summary = aie::pipeline::run(on);
  const Json off_metrics = metrics_of(off.out_dir);
  const Json on_metrics = metrics_of(on.out_dir);
  EXPECT_EQ(off_metrics.value("final_ba_iterations", -1), 0) << off_metrics;
  EXPECT_FALSE(off_metrics.at("slam_step_ms").contains("final_ba")) << off_metrics;
  EXPECT_EQ(on_metrics.value("final_ba_iterations", -1), 20) << on_metrics;
  EXPECT_EQ(on_metrics.value("final_ba_skipped_maps", -1), 0) << on_metrics;
  // The final BA has its own time, after the frame loop that fps counts, and
  // wall_s holds both (nested clocks, whatever the machine's load).
  ASSERT_TRUE(on_metrics.at("slam_step_ms").contains("final_ba")) << on_metrics;
  const double final_ba_s = on_metrics["slam_step_ms"]["final_ba"].get<double>() / 1000;
  const double loop_s = on_summary.frames_total / on_metrics.at("fps").get<double>();
  EXPECT_GT(final_ba_s, 0.0) << on_metrics;
  EXPECT_LE(loop_s + final_ba_s, on_metrics.at("wall_s").get<double>() * (1 + 1e-9)) << on_metrics;
  // A bound below the map's keyframes: skipped, and metrics.json says so.
  const std::string bounded = mission_with_slam("bounded_final_ba", "final_ba_max_keyframes: 3");
  auto skip = options(normal_sequence(), "final_ba_bounded", bounded);
  skip.max_frames = 30;
  const auto skip_summary = aie::pipeline::run(skip);
  const Json skip_metrics = metrics_of(skip.out_dir);
  ASSERT_GT(skip_summary.keyframes, 3) << skip_metrics;
  EXPECT_EQ(skip_metrics.value("final_ba_skipped_maps", -1), 1) << skip_metrics;
}

// The pool loop starts over the floor, a plane seen obliquely: two views
// leave two motions (ambiguous), and the frame before tells them apart once
// the path curves. Without that third view seed 1 initialised at 0.55 s,
// after seven ambiguous attempts. Over three loops each starts within 0.20 s,
// and the starts average at most 0.15 s.
TEST(RunE2E, ThePoolFloorInitialisesWithinAFewFramePairs) {
  double sum = 0;
  constexpr int kSeeds = 3;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const std::string name = "pool_floor_" + std::to_string(seed);
    const auto s = aie::pipeline::run(options(simulated(name, "normal", 20, seed), name));
    ASSERT_GE(s.init_time_s, 0.0) << "seed " << seed << ": " << s.metrics_json;
    EXPECT_LE(s.init_time_s, 0.20 + 1e-9) << "seed " << seed << ": " << s.metrics_json;
    EXPECT_GE(s.frames_tracked, 17) << "seed " << seed;
    sum += s.init_time_s;
  }
  EXPECT_LE(sum / kSeeds, 0.15) << "mean start over " << kSeeds << " loops";
}

// The seed-4 pool loop starts over the floor too; with 3x features before
// the start (not ORB-SLAM3's 5x) it initialises on its fourth frame (0.20 s):
// the three frames the initialiser waited through are posed against the new
// map, so the trajectory starts at the first frame, as close to the truth as
// the rest; ORB-SLAM3's rule (off) leaves them out.
TEST(RunE2E, TheFramesBeforeTheInitialisationArePosedOnceTheMapExists) {
  const fs::path floor = simulated("pool_floor_seed4", "normal", 30, 4);
  const auto on_options = options(floor, "posed_before_init", mission_with_slam("posed_3x", "init_feature_factor: 3"));
  const auto off_options = options(
      floor, "orb_start", mission_with_slam("orb_start", "init_feature_factor: 3 pose_frames_before_init: false"));
  const auto on = aie::pipeline::run(on_options);
  const auto off = aie::pipeline::run(off_options);
  ASSERT_GE(on.init_time_s, 0.15) << on.metrics_json;  // else there is nothing to pose
  EXPECT_EQ(on.init_time_s, off.init_time_s);
  const int waited = static_cast<int>(std::lround(on.init_time_s * 20)) - 1;  // between reference and initialising frame
  EXPECT_EQ(Json::parse(on.metrics_json).value("frames_posed_after_init", -1), waited) << on.metrics_json;
  EXPECT_EQ(Json::parse(off.metrics_json).value("frames_posed_after_init", -1), 0) << off.metrics_json;
  EXPECT_EQ(on.frames_tracked, off.frames_tracked + waited);
  EXPECT_EQ(on.frames_tracked, 30);

  const auto traj = aie::eval::read_tum((fs::path(on_options.out_dir) / "trajectory.txt").string());
  const auto truth = aie::eval::read_tum((floor / "groundtruth.txt").string());
  ASSERT_EQ(traj.size(), 30u);
  const auto e = aie::eval::evaluate(traj, truth, aie::eval::EvalOptions{});
  ASSERT_EQ(e.matched, 30u);
  // The posed frames are frames 1..waited: each within 3 mm of the truth, as
  // is the whole run (the map's scale is the truth's here, near enough).
  for (int i = 1; i <= waited; ++i) EXPECT_LT(e.ate_errors[i], 0.003) << "frame " << i << " at " << e.times[i] << " s";
  EXPECT_LT(e.ate.rms, 0.003);
  const auto orb = aie::eval::read_tum((fs::path(off_options.out_dir) / "trajectory.txt").string());
  ASSERT_EQ(orb.size(), 30u - waited);
  EXPECT_NEAR(orb.poses[1].timestamp, on.init_time_s, 1e-6);  // the first keyframe, then the initialising frame
}

// The seed-7 loop turns at 2 deg a frame over flat floor from the start:
// with 3x features before the start (5x, ORB-SLAM3's, starts it at 0.20 s)
// the plane's two motions stay consistent with every view, the first frame
// is replaced at 1 s and the map starts at 1.25 s. The frames before the new
// first frame are tracked backwards from it: all 40 frames get a pose, as
// close to the truth as the rest; ORB-SLAM3's rule leaves 24 out.
TEST(RunE2E, TheFramesBeforeAReplacedFirstFrameAreTrackedBackwards) {
  const fs::path turn = simulated("pool_turn_seed7", "normal", 40, 7);
  const auto on_options = options(turn, "tracked_backwards", mission_with_slam("turn_3x", "init_feature_factor: 3"));
  const auto off_options = options(
      turn, "orb_start_turn", mission_with_slam("orb_start_turn", "init_feature_factor: 3 pose_frames_before_init: false"));
  const auto on = aie::pipeline::run(on_options);
  const auto off = aie::pipeline::run(off_options);
  ASSERT_GT(on.init_time_s, 1.0) << on.metrics_json;  // else no first frame was replaced
  EXPECT_EQ(on.frames_tracked, 40) << on.metrics_json;
  EXPECT_LE(off.frames_tracked, 20) << off.metrics_json;
  const auto traj = aie::eval::read_tum((fs::path(on_options.out_dir) / "trajectory.txt").string());
  const auto truth = aie::eval::read_tum((turn / "groundtruth.txt").string());
  ASSERT_EQ(traj.size(), 40u);
  EXPECT_DOUBLE_EQ(traj.poses.front().timestamp, 0.0);
  const auto e = aie::eval::evaluate(traj, truth, aie::eval::EvalOptions{});
  ASSERT_EQ(e.matched, 40u);
  // Frames 0-20 came before the first frame that started the map: 1.9 mm
  // RMS, at most 4.9 mm (frame 1, 61 inliers), against 1.2 mm for the rest.
  double sum2 = 0;
  for (size_t i = 0; i <= 20; ++i) {
    EXPECT_LT(e.ate_errors[i], 0.007) << "frame " << i;
    sum2 += e.ate_errors[i] * e.ate_errors[i];
  }
  EXPECT_LT(std::sqrt(sum2 / 21), 0.003);
  EXPECT_NEAR(e.scale_drift, 1.0, 0.15);
}

// In the darkest water level 0's corners are mostly noise, even enhanced:
// ~50 matches a frame pair, below the 100 needed, so level 0 alone
// (ORB-SLAM3's rule) did not start until 5.6 s into the seed-1 loop. Matched
// over every level, the same pairs give ~500: on each of three loops the map
// starts within half a second, from pairs matched over every level.
TEST(RunE2E, TheDarkestWaterInitialisesFromTheCoarserLevels) {
  double seed1_start_s = -1;
  for (int seed = 1; seed <= 3; ++seed) {
    const std::string name = "darkest_" + std::to_string(seed);
    const auto a = aie::pipeline::run(options(simulated(name, "lowlight_C", 30, seed), name + "_default", "default"));
    EXPECT_GE(a.init_time_s, 0.0) << "seed " << seed << ": " << a.metrics_json;
    EXPECT_LE(a.init_time_s, 0.5) << "seed " << seed << ": " << a.metrics_json;
    EXPECT_GE(a.frames_tracked, 25) << "seed " << seed << ": " << a.metrics_json;
    EXPECT_GT(Json::parse(a.metrics_json).value("init_all_level_attempts", 0), 0) << "seed " << seed;
    if (seed == 1) seed1_start_s = a.init_time_s;
  }
  // The mission's setting reaches the initialiser: without the fallback no
  // pair is matched over every level, and the start comes no sooner.
  const std::string level0_mission = default_chain_with_slam(
      "default_level0", "init_feature_factor: 5 init_min_parallax_deg: 1.5 init_all_levels_fallback: false");
  const auto b = aie::pipeline::run(options(work_dir() / "darkest_1", "darkest_1_level0", level0_mission));
  EXPECT_EQ(Json::parse(b.metrics_json).value("init_all_level_attempts", -1), 0) << b.metrics_json;
  EXPECT_TRUE(b.init_time_s < 0 || b.init_time_s >= seed1_start_s) << b.metrics_json;
}

// Seed 5 of the darkest loop with 1500 features: for 12 frames the
// homography left the pool floor's two motions, and at 0.75 s the fundamental
// matrix, tried in its place, landed 4 deg from the twin: the map started
// 10 deg / 103 deg off the true motion and shrank tenfold over the loop. The
// fundamental matrix must now side with the homography's best motion, so the
// start waits for a pair that decides (1.25 s, 0.3 deg / 7 deg).
TEST(RunE2E, ThePoolFloorsTwinMotionDoesNotStartTheDarkestWater) {
  const fs::path dark = simulated("darkest_seed5", "lowlight_C", 40, 5);
  const std::string mission =
      default_chain_with_slam("default_1500", "features: 1500 init_feature_factor: 5 init_min_parallax_deg: 1.5");
  const auto s = aie::pipeline::run(options(dark, "darkest_seed5", mission));
  ASSERT_GE(s.init_time_s, 0.0) << s.metrics_json;
  EXPECT_GT(s.init_time_s, 0.75) << s.metrics_json;  // not from the ambiguous pairs
  ASSERT_TRUE(s.has_init_error) << s.metrics_json;
  EXPECT_LT(s.init_error.rotation_deg, 2.0) << s.metrics_json;
  EXPECT_LT(s.init_error.direction_deg, 20.0) << s.metrics_json;
}

// The darkest loop with 2000 features starts from every level's matches, and
// new points triangulated from short baselines out of its noisy coarse
// corners came out too close: within 3 s the map shrank to under half its
// size (ATE 33 mm). With the coarse-start parallax test it holds.
TEST(RunE2E, NoisyCoarsePointsDoNotShrinkAMapStartedFromTheCoarseLevels) {
  const fs::path dark = simulated("darkest_60", "lowlight_C", 60, 1);
  const std::string chain = "features: 2000 init_feature_factor: 5 init_min_parallax_deg: 1.5";
  const auto held = aie::pipeline::run(options(dark, "coarse_start", default_chain_with_slam("f2000", chain)));
  const auto shrunk = aie::pipeline::run(
      options(dark, "coarse_start_off", default_chain_with_slam("f2000_p0", chain + " coarse_start_parallax_power: 0")));
  ASSERT_TRUE(held.has_ate && shrunk.has_ate) << held.metrics_json << shrunk.metrics_json;
  EXPECT_GT(Json::parse(held.metrics_json).value("init_all_level_attempts", 0), 0);  // a coarse start
  EXPECT_GT(held.ate.scale_drift, 0.8) << held.metrics_json;  // measured 0.92, 10.8 mm
  EXPECT_LT(held.ate.ate.rms, 0.02) << held.metrics_json;
  // The rule reaches the core: without it the map is built from other points.
  // (With the classifier trained on the simulator alone, 12 of these 60 dark
  // frames were dehazed and the map without the rule collapsed, scale drift
  // 0.43; the shipped classifier calls all 60 lowlight and it holds either way,
  // so the collapse is no longer asserted here.)
  EXPECT_NE(held.map_points, shrunk.map_points) << held.metrics_json << shrunk.metrics_json;
}

// The paper's camera has a strong barrel distortion (k1 -0.29). Keypoints are
// undistorted with camera.yaml's model before any geometry: the distorted
// loop tracks as well as a pinhole one would, while the same images read as
// a pinhole (distortion zeroed in camera.yaml) bend the map.
TEST(RunE2E, ALensWithDistortionIsUndistortedBeforeTheGeometry) {
  aie::sim::SimulateOptions o;
  o.out_dir = (work_dir() / "distorted").string();
  o.trajectory.frames = 80;
  o.distortion = true;
  aie::sim::simulate_sequence(o);
  const fs::path distorted(o.out_dir);
  const fs::path as_pinhole = work_dir() / "distorted_as_pinhole";
  fs::create_directories(as_pinhole / "rgb");
  for (const char* f : {"rgb.txt", "groundtruth.txt"}) fs::copy_file(distorted / f, as_pinhole / f);
  for (fs::directory_iterator it(distorted / "rgb"), end; it != end; ++it)
    fs::copy_file(it->path(), as_pinhole / "rgb" / it->path().filename());
  std::string yaml = slurp(distorted / "camera.yaml");
  ASSERT_NE(yaml.find("Camera1.k1: -0.28"), std::string::npos) << yaml;
  for (const char* k : {"k1", "k2", "p1", "p2", "k3"})
    yaml = std::regex_replace(yaml, std::regex(std::string("Camera1\\.") + k + ": [-0-9.e]+"),
                              std::string("Camera1.") + k + ": 0.0");
  std::ofstream((as_pinhole / "camera.yaml").string()) << yaml;
  const auto lens = aie::pipeline::run(options(distorted, "distorted_run"));
  const auto pinhole = aie::pipeline::run(options(as_pinhole, "distorted_as_pinhole_run"));
  ASSERT_TRUE(lens.has_ate) << lens.metrics_json;
  ASSERT_TRUE(pinhole.has_ate) << pinhole.metrics_json;
  EXPECT_GE(lens.frames_tracked, 76) << lens.metrics_json;
  EXPECT_LT(lens.ate.ate.rms, 0.004) << lens.metrics_json;  // 0.5% of the 0.8 m path; measured 1.5 mm
  EXPECT_GT(pinhole.ate.ate.rms, 4 * lens.ate.ate.rms) << pinhole.metrics_json;  // measured 31 mm
}

// Threaded runs on recorded data wait for local mapping; a mission for a live
// camera must not (metrics.json says which pacing ran and where the time went).
TEST(RunE2E, TheMissionsLiveCameraSettingReachesTheTracker) {
  const std::string mission = mission_with_slam("live", "live_camera: true");
  auto live = options(normal_sequence(), "live", mission);
  auto recorded = options(normal_sequence(), "recorded");
  live.deterministic = recorded.deterministic = false;
  live.max_frames = recorded.max_frames = 40;
  const auto live_summary = aie::pipeline::run(live);
  const auto recorded_summary = aie::pipeline::run(recorded);
  EXPECT_FALSE(live_summary.waits_for_local_mapping);
  EXPECT_EQ(live_summary.mapping_wait_s, 0.0);
  EXPECT_TRUE(recorded_summary.waits_for_local_mapping);
  const Json live_metrics = metrics_of(live.out_dir);
  const Json recorded_metrics = metrics_of(recorded.out_dir);
  EXPECT_EQ(live_metrics.value("waits_for_local_mapping", Json()), false) << live_metrics;
  ASSERT_TRUE(live_metrics.contains("slam_step_ms") && live_metrics["slam_step_ms"].is_object()) << live_metrics;
  EXPECT_FALSE(live_metrics["slam_step_ms"].contains("track_wait_for_mapping")) << live_metrics;
  EXPECT_TRUE(live_metrics["slam_step_ms"].contains("extract_orb")) << live_metrics;
  EXPECT_EQ(recorded_metrics.value("waits_for_local_mapping", Json()), true) << recorded_metrics;
}

TEST(RunE2E, DeterministicModeGivesTheSameTrajectoryTwice) {
  auto a = options(normal_sequence(), "det_a");
  auto b = options(normal_sequence(), "det_b");
  a.max_frames = b.max_frames = 60;
  aie::pipeline::run(a);
  aie::pipeline::run(b);
  const std::string ta = slurp(fs::path(a.out_dir) / "trajectory.txt");
  EXPECT_GT(ta.size(), 1000u);
  EXPECT_EQ(ta, slurp(fs::path(b.out_dir) / "trajectory.txt"));
  EXPECT_EQ(slurp(fs::path(a.out_dir) / "map.ply"), slurp(fs::path(b.out_dir) / "map.ply"));
}

TEST(RunE2E, RunsWithoutGroundTruthAndSkipsABadFrame) {
  const fs::path seq = copy_without_groundtruth("no_gt");
  std::ofstream(((seq / "rgb").string() + "/000040.png").c_str(), std::ios::trunc) << "not a png";
  auto o = options(seq, "no_gt_run");
  o.max_frames = 70;
  const auto s = aie::pipeline::run(o);
  EXPECT_FALSE(s.has_ate);
  EXPECT_EQ(s.frames_skipped, 1);
  EXPECT_EQ(s.frames_total, 70);
  const Json metrics = metrics_of(o.out_dir);
  EXPECT_FALSE(metrics.contains("ate_rms")) << metrics;
  EXPECT_FALSE(metrics.contains("ate_rms_percent_of_distance")) << metrics;
  EXPECT_EQ(metrics.value("frames_skipped", -1), 1) << metrics;

  o.skip_bad_frames = false;
  o.out_dir = (work_dir() / "no_gt_strict").string();
  try {
    aie::pipeline::run(o);
    FAIL() << "a corrupt frame must be fatal with skip_bad_frames = false";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("000040.png"), std::string::npos) << e.what();
  }
}

TEST(RunE2E, ABrokenGroundTruthCostsTheAteNotTheOutputs) {
  const fs::path seq = copy_without_groundtruth("bad_gt");
  std::ofstream((seq / "groundtruth.txt").string()) << "0.0 1 2 3 0 0 0 1\n0.05 1 2 three 0 0 0 1\n";
  auto o = options(seq, "bad_gt_run");
  o.max_frames = 30;
  const auto s = aie::pipeline::run(o);
  EXPECT_FALSE(s.has_ate);
  EXPECT_TRUE(fs::exists(fs::path(o.out_dir) / "trajectory.txt"));
  EXPECT_TRUE(fs::exists(fs::path(o.out_dir) / "map.ply"));
  const Json metrics = metrics_of(o.out_dir);
  ASSERT_TRUE(metrics.contains("ate_error") && metrics["ate_error"].is_string()) << metrics;
  EXPECT_NE(metrics["ate_error"].get<std::string>().find("groundtruth.txt:2"), std::string::npos) << metrics;
}

TEST(RunE2E, GroundTruthThatStartsLateGivesTheAteButSaysWhyTheStartIsNotJudged) {
  // Ground truth from 0.5 s on (as when a motion-capture system picks the
  // vehicle up late): the first keyframes, at 0.15 s or earlier, have none.
  const fs::path seq = copy_without_groundtruth("late_gt");
  std::ifstream in((normal_sequence() / "groundtruth.txt").string());
  std::ofstream gt((seq / "groundtruth.txt").string());
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#' && std::stod(line) >= 0.5) gt << line << '\n';
  gt.close();
  auto o = options(seq, "late_gt_run");
  o.max_frames = 40;
  const auto s = aie::pipeline::run(o);
  ASSERT_GE(s.init_time_s, 0.0);
  ASSERT_LT(s.init_time_s, 0.5);
  EXPECT_TRUE(s.has_ate);
  EXPECT_FALSE(s.has_init_error);
  const Json metrics = metrics_of(o.out_dir);
  ASSERT_TRUE(metrics.contains("init_rotation_error_deg")) << metrics;
  EXPECT_TRUE(metrics["init_rotation_error_deg"].is_null()) << metrics;
  EXPECT_EQ(metrics.value("init_error_reason", "").rfind("relative_motion_error: the ground truth has no pose within", 0), 0u)
      << metrics;
}

TEST(RunE2E, ASequenceThatNeverInitialisesEndsWithAReport) {
  const fs::path seq = work_dir() / "blank";
  fs::create_directories(seq);
  const cv::Mat flat(480, 640, CV_8UC3, cv::Scalar(90, 110, 40));
  for (int i = 0; i < 12; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", i);
    cv::imwrite((seq / name).string(), flat);
  }
  auto o = options(seq, "blank_run");
  o.image_fps = 10;
  o.camera = (seq / "camera.yaml").string();
  aie::camera::save_camera_yaml(aie::camera::paper_camera(false), o.camera);
  const auto s = aie::pipeline::run(o);
  EXPECT_EQ(s.frames_total, 12);
  EXPECT_EQ(s.frames_tracked, 0);
  EXPECT_LT(s.init_time_s, 0);
  const Json metrics = metrics_of(o.out_dir);
  EXPECT_EQ(metrics.value("initialized", Json()), false) << metrics;
  EXPECT_TRUE(metrics.value("init_failures", Json::object()).contains("too_few_features")) << metrics;
  EXPECT_TRUE(aie::eval::read_tum((fs::path(o.out_dir) / "trajectory.txt").string()).empty());
}

TEST(RunE2E, MissingDatasetOrCameraIsAClearError) {
  auto o = options(work_dir() / "does_not_exist", "missing");
  try {
    aie::pipeline::run(o);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("does_not_exist"), std::string::npos) << e.what();
  }
  const fs::path seq = work_dir() / "no_camera";
  fs::create_directories(seq);
  cv::imwrite((seq / "0000.png").string(), cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(50)));
  auto n = options(seq, "no_camera_run");
  n.image_fps = 10;
  try {
    aie::pipeline::run(n);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no camera"), std::string::npos) << e.what();
  }
}

TEST(RunE2E, AdaptiveMissionLabelsFramesAndEnhancesDegradedWater) {
  auto o = options(simulated("dark", "lowlight_B", 30, 9), "dark_default", "default");
  const auto s = aie::pipeline::run(o);
  EXPECT_EQ(s.frames_total, 30);
  EXPECT_EQ(s.enhancement_failures, 0);
  int labelled = 0;
  for (const auto& [label, count] : s.labels) labelled += count;
  EXPECT_EQ(labelled, 30);
  // Most frames are recognised as dark, and dark frames get SUB-CLAHE.
  const int dark = (s.labels.count("lowlight") ? s.labels.at("lowlight") : 0) +
                   (s.labels.count("lowlight_turbid") ? s.labels.at("lowlight_turbid") : 0);
  EXPECT_GE(dark, 24);
  EXPECT_NE(slurp(fs::path(o.out_dir) / "frames.csv").find(",lowlight,clahe_sub,"), std::string::npos);
}

namespace {

// The pool loop with frames [first, first + count) black, as a camera whose
// light fails, in the sequence folder itself (the PNGs of those frames
// replaced); the first good frame after the gap is on the second lap, over
// ground mapped about 20 s earlier (docs/experiments/2026-12-22-relocalisation.md).
fs::path loop_with_blackout(const std::string& name, int frames, int first, int count) {
  const fs::path seq = simulated(name, "normal", frames, 1);
  std::ifstream list((seq / "rgb.txt").string());
  std::string line;
  int index = 0;
  while (std::getline(list, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (index >= first && index < first + count) {
      const std::string png = (seq / line.substr(line.find(' ') + 1)).string();
      const cv::Mat image = cv::imread(png, cv::IMREAD_UNCHANGED);
      EXPECT_FALSE(image.empty()) << png;
      cv::imwrite(png, cv::Mat::zeros(image.size(), image.type()));
    }
    ++index;
  }
  EXPECT_EQ(index, frames);
  return seq;
}

// The map and relocalized columns of frames.csv (the two before collapse, which noise and block_contrast follow), by row.
std::vector<std::pair<int, int>> map_columns(const fs::path& out_dir) {
  std::ifstream csv((out_dir / "frames.csv").string());
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header.substr(header.rfind(",error,")), ",error,map,relocalized,collapse,noise,block_contrast")
      << "appended after the old columns";
  std::vector<std::pair<int, int>> out;
  while (std::getline(csv, row)) {
    const size_t block = row.rfind(','), noise = row.rfind(',', block - 1), collapse = row.rfind(',', noise - 1),
                 last = row.rfind(',', collapse - 1), before = row.rfind(',', last - 1);
    out.emplace_back(std::stoi(row.substr(before + 1, last - before - 1)),
                     std::stoi(row.substr(last + 1, collapse - last - 1)));
  }
  return out;
}

}  // namespace

// 2 s without light on the second lap: the run comes back into its one map
// by relocalisation, and metrics.json and frames.csv say so; with the
// mission's relocalisation_window_s: 0 the same gap starts a second map.
TEST(RunE2E, ABlackoutOverMappedGroundReturnsToTheMapAndSaysSo) {
  const int frames = 520, first_black = 460, black = 40;
  const fs::path seq = loop_with_blackout("blackout", frames, first_black, black);
  auto o = options(seq, "blackout_baseline");
  aie::pipeline::run(o);
  const Json m = metrics_of(o.out_dir);
  EXPECT_EQ(m["maps"], 1) << m;
  ASSERT_GE(m["relocalisations"].get<int>(), 1) << m;
  ASSERT_EQ(m["relocalisation_events"].size(), m["relocalisations"].get<size_t>()) << m;
  const Json& back = m["relocalisation_events"][0];
  std::printf("relocalisation: %s\n", back.dump().c_str());
  // The first good frame is at 25 s (20 fps); the loss came at or after the first black frame.
  EXPECT_GE(back["timestamp"].get<double>(), (first_black + black) / 20.0 - 1e-6) << back;
  EXPECT_GE(back["frames_lost"].get<int>(), 1) << back;
  EXPECT_LE(back["frames_lost"].get<int>(), black + 20) << back;
  EXPECT_GT(back["seconds_lost"].get<double>(), 0) << back;
  EXPECT_EQ(back["map_id"], 0) << back;
  EXPECT_EQ(back["other_map"], false) << back;
  EXPECT_GE(m["relocalisation_attempts"].get<int>(), 1) << m;
  EXPECT_GE(m["keyframes_indexed"].get<int>(), 10) << m;

  const auto rows = map_columns(o.out_dir);
  ASSERT_EQ(rows.size(), static_cast<size_t>(frames));
  int posed_after = 0, relocalized = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_TRUE(rows[i].first == 0 || rows[i].first == -1) << "row " << i << ": map " << rows[i].first;
    if (i >= static_cast<size_t>(first_black + black) && rows[i].first == 0) ++posed_after;
    if (rows[i].second == 1) {
      ++relocalized;
      EXPECT_EQ(rows[i].first, 0) << "row " << i << ": a relocalised frame has its pose";
    }
  }
  EXPECT_EQ(relocalized, m["relocalisations"].get<int>());
  EXPECT_GE(posed_after, frames - first_black - black - 5) << "the frames after the gap are posed in map 0";

  // Without relocalisation (the mission's key reaches the core), a new map.
  auto off = options(seq, "blackout_no_reloc", mission_with_slam("no_reloc", "relocalisation_window_s: 0"));
  aie::pipeline::run(off);
  const Json n = metrics_of(off.out_dir);
  EXPECT_EQ(n["relocalisations"], 0) << n;
  EXPECT_EQ(n["maps"], 2) << n;
  EXPECT_EQ(n["relocalisation_attempts"], 0) << n;
  int in_map_1 = 0;
  for (const auto& [map, relocalised] : map_columns(off.out_dir)) in_map_1 += map == 1 && relocalised == 0;
  EXPECT_GT(in_map_1, 0) << "frames.csv's map column names the new map";
}
