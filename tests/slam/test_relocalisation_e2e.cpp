// Relocalisation end to end on the rendered room: a kidnapped camera (the
// sequence jumps back to a place mapped earlier) and a blackout (2 s of black
// frames on the second lap) both return to the first map within 0.5 s,
// without a new map, and the blackout costs little accuracy.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "aie/slam/system.hpp"
#include "synthetic_scene.hpp"

namespace aie::slam {
namespace {

constexpr double kFps = 20.0;

struct RunResult {
  std::vector<StampedPose> trajectory;
  std::vector<TrackResult> results;
  Stats stats;
  double ate = 0;
};

// Tracks frames[i] (indices into the rendered lap, or -1 for a black frame) at 20 fps.
RunResult run(const std::vector<int>& frames, const std::vector<StampedPose>& lap, const std::vector<cv::Mat>& images,
        const Config& config) {
  System slam(test::test_camera(), config);
  const cv::Mat black = cv::Mat::zeros(images.front().size(), images.front().type());
  std::vector<StampedPose> truth;
  RunResult r;
  for (size_t k = 0; k < frames.size(); ++k) {
    const double t = k / kFps;
    const int i = frames[k];
    r.results.push_back(slam.track(i < 0 ? black : images[i], t));
    if (i >= 0) truth.push_back({t, lap[i].T_world_cam, 0});
  }
  slam.shutdown();
  r.trajectory = slam.trajectory();
  r.stats = slam.stats();
  int matched = 0;
  r.ate = test::ate_rms_sim3(r.trajectory, truth, &matched);
  return r;
}

struct Room {
  std::vector<StampedPose> lap;
  std::vector<cv::Mat> images;
};

// `frames` frames of the room's 1 m circle, one lap per `period_s`.
const Room& room(int frames, double period_s) {
  static std::map<std::pair<int, double>, Room> rooms;
  Room& r = rooms[{frames, period_s}];
  if (r.images.empty()) {
    test::SyntheticRoom scene(8, 8, 3, 7);
    r.lap = test::circle_trajectory(frames, kFps, 1.0, period_s);
    for (const auto& p : r.lap) r.images.push_back(scene.render(test::test_camera(), p.T_world_cam));
  }
  return r;
}

// The first frame at or after `from` with state Ok, or -1.
int first_tracked(const RunResult& r, size_t from) {
  for (size_t k = from; k < r.results.size(); ++k)
    if (r.results[k].state == TrackingState::Ok) return static_cast<int>(k);
  return -1;
}

std::string describe(const RunResult& r) {
  std::string s = "maps " + std::to_string(r.stats.maps) + ", tracked " + std::to_string(r.stats.frames_tracked) +
                  ", lost " + std::to_string(r.stats.frames_lost) + ", relocalisations " +
                  std::to_string(r.stats.relocalisations.size()) + " (attempts " +
                  std::to_string(r.stats.relocalisation_attempts) + "), ATE " + std::to_string(r.ate * 1000) + " mm";
  for (const auto& e : r.stats.relocalisations)
    s += "\n  at " + std::to_string(e.timestamp) + " s into map " + std::to_string(e.map_id) + " after " +
         std::to_string(e.frames_lost) + " frames";
  return s;
}

// 0.6 of a lap, then the camera is carried back to where it was at 1 s and
// goes on from there: tracking loses it and relocalises in the first map.
TEST(Relocalisation, AKidnappedCameraReturnsToItsMapWithinHalfASecond) {
  const Room& rm = room(200, 10.0);
  std::vector<int> frames;
  for (int i = 0; i < 120; ++i) frames.push_back(i);
  for (int i = 20; i < 100; ++i) frames.push_back(i);
  Config config;
  config.deterministic = true;
  const RunResult r = run(frames, rm.lap, rm.images, config);
  std::printf("kidnapped: %s\n", describe(r).c_str());
  EXPECT_EQ(r.stats.maps, 1) << describe(r);
  ASSERT_EQ(r.stats.relocalisations.size(), 1u) << describe(r);
  const Relocalisation& e = r.stats.relocalisations.front();
  EXPECT_EQ(e.map_id, 0u);
  EXPECT_FALSE(e.other_map);
  const int back = first_tracked(r, 121);
  ASSERT_GE(back, 0) << describe(r);
  EXPECT_LE(back - 120, static_cast<int>(0.5 * kFps)) << describe(r);
  EXPECT_TRUE(r.results[back].relocalized);
  EXPECT_EQ(r.results[back].map_id, 0);
  EXPECT_GE(r.stats.frames_tracked, static_cast<int>(frames.size()) - 15) << describe(r);
  // Both parts in one frame: one Sim(3) fits them all.
  EXPECT_LT(r.ate, 0.01) << describe(r);
}

// The same in the threaded mode: tracking queries the database and locks the
// candidates' map while local mapping indexes and culls keyframes (the
// ThreadSanitizer pass runs this one).
TEST(Relocalisation, AKidnappedCameraRelocalisesWithLocalMappingInItsThread) {
  const Room& rm = room(200, 10.0);
  std::vector<int> frames;
  for (int i = 0; i < 120; ++i) frames.push_back(i);
  for (int i = 20; i < 100; ++i) frames.push_back(i);
  Config config;
  config.threaded = true;
  const RunResult r = run(frames, rm.lap, rm.images, config);
  std::printf("kidnapped, threaded: %s\n", describe(r).c_str());
  EXPECT_EQ(r.stats.maps, 1) << describe(r);
  ASSERT_GE(r.stats.relocalisations.size(), 1u) << describe(r);
  EXPECT_EQ(r.stats.relocalisations.front().map_id, 0u);
  EXPECT_GT(r.stats.keyframes_indexed, 0);
  const int back = first_tracked(r, 121);
  ASSERT_GE(back, 0) << describe(r);
  EXPECT_LE(back - 120, static_cast<int>(0.5 * kFps)) << describe(r);
}

// Frames 180-219 (2 s) black; frame 220 sees the place of frame 20 of the
// first lap. The camera returns into the same map within 0.5 s and the ATE
// stays within 1.5x that of the run without the blackout.
TEST(Relocalisation, ABlackoutOfTwoSecondsReturnsToTheSameMap) {
  const Room& rm = room(400, 10.0);
  std::vector<int> whole, blackout;
  for (int i = 0; i < 400; ++i) {
    whole.push_back(i);
    blackout.push_back(i >= 180 && i < 220 ? -1 : i);
  }
  Config config;
  config.deterministic = true;
  const RunResult base = run(whole, rm.lap, rm.images, config);
  const RunResult r = run(blackout, rm.lap, rm.images, config);
  std::printf("uninterrupted: %s\nblackout:      %s\n", describe(base).c_str(), describe(r).c_str());
  ASSERT_EQ(base.stats.maps, 1) << describe(base);
  EXPECT_EQ(r.stats.maps, 1) << describe(r);
  ASSERT_GE(r.stats.relocalisations.size(), 1u) << describe(r);
  EXPECT_EQ(r.stats.relocalisations.front().map_id, 0u);
  // Black frames cannot be tried, so they do not use up the window: no frame
  // went back to the initialiser (whose frames have five times the features).
  EXPECT_EQ(r.stats.frames_not_initialized, base.stats.frames_not_initialized) << describe(r);
  const int back = first_tracked(r, 180);
  ASSERT_GE(back, 220) << describe(r);
  EXPECT_LE(back - 220, static_cast<int>(0.5 * kFps)) << describe(r);
  EXPECT_LE(r.ate, 1.5 * base.ate) << describe(r) << "\nuninterrupted " << base.ate * 1000 << " mm";
  // Every pose after the return is in map 0.
  for (size_t k = back; k < r.results.size(); ++k) {
    if (!r.results[k].has_pose) continue;
    EXPECT_EQ(r.results[k].map_id, 0) << "frame " << k;
  }
}

// Relocalisation off (window 0): the same blackout starts a second map, as
// before place recognition.
TEST(Relocalisation, WithTheWindowAtZeroABlackoutStartsANewMap) {
  const Room& rm = room(400, 10.0);
  std::vector<int> blackout;
  for (int i = 0; i < 400; ++i) blackout.push_back(i >= 180 && i < 220 ? -1 : i);
  Config config;
  config.deterministic = true;
  config.relocalisation_window_s = 0;
  const RunResult r = run(blackout, rm.lap, rm.images, config);
  EXPECT_EQ(r.stats.relocalisations.size(), 0u);
  EXPECT_EQ(r.stats.relocalisation_attempts, 0);
  EXPECT_EQ(r.stats.maps, 2) << describe(r);
}

}  // namespace
}  // namespace aie::slam
