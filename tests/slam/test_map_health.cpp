// The map-health monitor on series of keyframe statistics: what a sound map
// and a collapsing one look like to it, without a map or a tracker.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "aie/slam/module/map_health.hpp"

namespace aie::slam {
namespace {

// A camera moving at `step` map units per keyframe along x, its points at
// median distance `range`.
KeyframeHealth keyframe(int k, double x, double range) {
  KeyframeHealth h;
  h.timestamp = 0.15 * k;  // a keyframe every 3 frames at 20 fps
  h.center = Eigen::Vector3d(x, 0, 0);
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

}  // namespace
}  // namespace aie::slam
