// The map-health monitor on series of keyframe statistics, and on keyframes
// made from a known scene: what a sound map, a turning camera and a
// collapsing map look like to it, without a tracker.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include "aie/slam/data/keyframe.hpp"
#include "aie/slam/module/map_health.hpp"
#include "map_fixture.hpp"

namespace aie::slam {
namespace {

std::shared_ptr<const CameraGeometry> series_camera() {
  static const auto camera = std::make_shared<CameraGeometry>(test::test_camera());
  return camera;
}

// A camera at x on the x axis looking along z, its 150 points spread over its
// image, each at distance `range`.
KeyframeHealth keyframe(int k, double x, double range) {
  KeyframeHealth h;
  h.timestamp = 0.15 * k;  // a keyframe every 3 frames at 20 fps
  h.center = Eigen::Vector3d(x, 0, 0);
  h.T_cw = Eigen::Isometry3d(Eigen::Translation3d(-h.center));
  h.camera = series_camera();
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j < 10; ++j)
      h.positions.push_back(h.center + range * h.camera->unproject_normalized({40.0 + 40 * i, 40.0 + 44 * j}).normalized());
  h.median_range = range;
  h.median_depth = 0.8 * range;
  h.points = 150;
  h.tracked = 150;
  return h;
}

// The first keyframe of the series that gave a verdict (-1: none).
template <typename RangeOf>
int first_verdict(MapHealthMonitor& monitor, int keyframes, double step, RangeOf range_of) {
  for (int k = 0; k < keyframes; ++k)
    if (monitor.observe_keyframe(keyframe(k, step * k, range_of(k)))) return k;
  return -1;
}

// Clear water: the median distance wanders by +-10% from keyframe to
// keyframe (new ground, noise) over 200 keyframes (30 s).
TEST(MapHealth, ASoundMapWithNoisyDepthsStaysQuiet) {
  MapHealthMonitor monitor(0);
  const int k = first_verdict(monitor, 200, 0.03, [](int i) { return 1.0 + 0.1 * std::sin(1.7 * i) * std::cos(0.31 * i); });
  EXPECT_EQ(k, -1);
  EXPECT_LT(monitor.unexplained_shrink(), 1.3);
  EXPECT_NEAR(monitor.reference_range(), 1.0, 0.1);
}

// The ROV descends from 2 m to 0.5 m above the floor: the scene comes 4x
// closer, but no faster than the camera moves towards it.
TEST(MapHealth, ASceneApproachedByTheCameraIsNoCollapse) {
  MapHealthMonitor monitor(0);
  EXPECT_EQ(first_verdict(monitor, 60, 0.025, [](int i) { return std::max(0.5, 2.0 - 0.025 * i); }), -1);
}

// A scene that comes closer once (a wall or a coral head enters the view)
// and stays: a one-off drop under the factor is not a trend.
TEST(MapHealth, OneStepCloserIsNoCollapse) {
  MapHealthMonitor monitor(0);
  EXPECT_EQ(first_verdict(monitor, 100, 0.03, [](int i) { return i < 50 ? 1.2 : 0.7; }), -1);
}

// The collapse measured on the simulator (dark water, 2000 features): the
// points' median distance shrank 5% a keyframe while the keyframe baseline
// was 1-2% of it, i.e. the scale fell by half in about 2 s.
TEST(MapHealth, AMapWhoseScaleShrinksFasterThanTheCameraMovesFires) {
  MapHealthMonitor monitor(3);
  double x = 0;
  std::optional<CollapseVerdict> verdict;
  int k = 0;
  double range = 0.8;
  for (; k < 80 && !verdict; ++k) {
    range = k < 10 ? 0.8 : 0.8 * std::pow(0.95, k - 10);
    x += 0.015 * range;  // the tracked motion shrinks with the map
    verdict = monitor.observe_keyframe(keyframe(k, x, range));
  }
  ASSERT_TRUE(verdict);
  EXPECT_EQ(verdict->reason, "scale_shrink");
  EXPECT_GT(verdict->unexplained, 2.0);
  // Within 3 s (20 keyframes) of the shrink's start, before the map is at a quarter of its size.
  EXPECT_LE(k - 10, 20);
  EXPECT_GT(verdict->depth_ratio, 0.25);
  EXPECT_LT(verdict->depth_ratio, 0.6);
  EXPECT_EQ(monitor.map_id(), 3u);
}

// A keyframe with too few points is not a measurement: a run of them with
// absurd medians changes nothing.
TEST(MapHealth, KeyframesWithFewPointsAreIgnored) {
  MapHealthMonitor monitor(0);
  for (int k = 0; k < 20; ++k) EXPECT_FALSE(monitor.observe_keyframe(keyframe(k, 0.03 * k, 1.0)));
  for (int k = 20; k < 40; ++k) {
    KeyframeHealth h = keyframe(k, 0.03 * k, 1.0 / (k - 18));
    h.points = 10;
    EXPECT_FALSE(monitor.observe_keyframe(h)) << k;
  }
  EXPECT_DOUBLE_EQ(monitor.unexplained_shrink(), 1.0);
}

// Where the camera does not move at all, a fall of the median distance by
// the factor already counts (nothing can explain it).
TEST(MapHealth, TheFactorIsTheShrinkBeyondTheMotion) {
  MapHealthParams p;
  p.shrink_factor = 2.0;
  MapHealthMonitor still(0, p);
  EXPECT_FALSE(still.observe_keyframe(keyframe(0, 0, 1.0)));
  EXPECT_FALSE(still.observe_keyframe(keyframe(1, 0, 0.55)));  // 1.8x
  const auto v = still.observe_keyframe(keyframe(2, 0, 0.45));  // 2.2x
  ASSERT_TRUE(v);
  EXPECT_NEAR(v->unexplained, 1.0 / 0.45, 1e-9);
}

// A loop closed between two keyframes rescaled the map (here to 0.45 of its
// size): the next keyframe's points are 2.2x closer in numbers, but in
// another frame, so the pair is not compared; without the correction the
// same step is a collapse.
TEST(MapHealth, AStepAcrossALoopCorrectionIsNotCompared) {
  MapHealthParams p;
  p.shrink_factor = 2.0;
  for (const bool corrected : {true, false}) {
    MapHealthMonitor monitor(0, p);
    EXPECT_FALSE(monitor.observe_keyframe(keyframe(0, 0, 1.0)));
    KeyframeHealth after = keyframe(1, 0, 0.45);
    after.map_corrections = corrected ? 1 : 0;
    const auto verdict = monitor.observe_keyframe(after);
    EXPECT_EQ(verdict.has_value(), !corrected) << (corrected ? "corrected" : "not corrected");
    // After the correction, keyframes of the new frame are compared again.
    if (corrected) {
      KeyframeHealth next = keyframe(2, 0, 0.2);
      next.map_corrections = 1;
      EXPECT_TRUE(monitor.observe_keyframe(next));
    }
  }
}

// Keyframes made as tracking makes them: a camera at T_cw seeing those of
// `scene` that fall in its image, each a map point of its own.
class SceneKeyframes {
 public:
  explicit SceneKeyframes(std::vector<Eigen::Vector3d> scene) : scene_(std::move(scene)) {}
  KeyframeHealth measure(uint64_t id, const Eigen::Isometry3d& T_cw) {
    std::vector<Eigen::Vector3d> seen;
    for (const auto& X : scene_) {
      const Eigen::Vector3d pc = T_cw * X;
      if (pc.z() > 0.05 && camera_->in_image(camera_->project(pc))) seen.push_back(X);
    }
    auto f = std::make_shared<Features>();
    for (const auto& X : seen) {
      const Eigen::Vector2d px = camera_->project(T_cw * X);
      f->keypoints.emplace_back(cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y())), 31.0f);
      f->undistorted.push_back(px);
    }
    KeyFrame kf(id, 0, test::assemble_frame(3 * id, T_cw, camera_, pyramid_, f));
    for (size_t i = 0; i < seen.size(); ++i) kf.map_points[i] = std::make_shared<MapPoint>(next_point_++, 0, seen[i], &kf);
    return measure_keyframe(kf, static_cast<int>(seen.size()));
  }

 private:
  std::vector<Eigen::Vector3d> scene_;
  std::shared_ptr<const CameraGeometry> camera_ = std::make_shared<CameraGeometry>(test::test_camera());
  std::shared_ptr<const ScalePyramid> pyramid_ = std::make_shared<ScalePyramid>(8, 1.2);
  uint64_t next_point_ = 0;
};

// An ROV at rest tilting its camera from a wall 3 m ahead down to the floor
// 1 m below, 3 degrees a keyframe: the points in view come 2.7x closer
// (wall to floor) with no baseline, yet no point moved. The points both
// keyframes can see keep their distance; that is what a collapse changes.
TEST(MapHealth, ACameraPitchingFromAFarWallToTheNearFloorIsNoCollapse) {
  std::vector<Eigen::Vector3d> scene;  // x right, y down, z forward; a point every 10 cm
  for (double x = -5; x <= 5; x += 0.1) {
    for (double y = -3; y < 1; y += 0.1) scene.emplace_back(x, y, 3.0);   // the wall
    for (double z = 0.1; z < 3; z += 0.1) scene.emplace_back(x, 1.0, z);  // the floor
  }
  SceneKeyframes keyframes(scene);
  MapHealthMonitor monitor(0);
  double first_range = 0, last_range = 0;
  for (int k = 0; k <= 25; ++k) {
    Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
    T_wc.linear() = Eigen::AngleAxisd(-3.0 * k * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const KeyframeHealth h = keyframes.measure(static_cast<uint64_t>(k), T_wc.inverse());
    ASSERT_GE(h.points, 100) << k;
    (k == 0 ? first_range : last_range) = h.median_range;
    EXPECT_FALSE(monitor.observe_keyframe(h)) << "keyframe " << k << ", pitched " << 3 * k << " degrees";
  }
  EXPECT_GT(first_range / last_range, 2.0) << "the scene in view came closer by more than the factor";
  EXPECT_LT(monitor.unexplained_shrink(), 1.1);
}

// The same scene where each keyframe's new points come out 5% closer than
// the ones before them in the same place (too short baselines) while the
// camera creeps forward: the shared view shrinks; it fires.
TEST(MapHealth, PointsInTheSharedViewComingCloserThanTheCameraMovesFire) {
  MapHealthMonitor monitor(0);
  std::optional<CollapseVerdict> verdict;
  int k = 0;
  double z = 0;
  for (; k < 60 && !verdict; ++k) {
    const double scale = k < 5 ? 1.0 : std::pow(0.95, k - 5);
    std::vector<Eigen::Vector3d> scene;
    for (double x = -3; x <= 3; x += 0.1)
      for (double y = -2; y <= 2; y += 0.1) scene.emplace_back(x * scale, y * scale, z + 3.0 * scale);
    SceneKeyframes keyframes(scene);
    Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
    T_wc.translation() = Eigen::Vector3d(0, 0, z);
    verdict = monitor.observe_keyframe(keyframes.measure(static_cast<uint64_t>(k), T_wc.inverse()));
    z += 0.015 * 3.0 * scale;  // the tracked motion shrinks with the map
  }
  ASSERT_TRUE(verdict);
  // Within 4 s of the shrink's start, before the map is at a quarter of its size.
  EXPECT_LE(k - 5, 27);
  EXPECT_GT(verdict->depth_ratio, 0.25);
}

}  // namespace
}  // namespace aie::slam
