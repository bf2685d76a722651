// Loop closing end to end on rendered scenes: two laps of the textured room
// close a loop and lower the ATE, the global BA after it lowers it further
// (deterministic) and runs while tracking goes on (threaded); a corridor whose wall and floor repeat one
// tile (look-alike places, as a repetitive seabed) closes none.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "aie/slam/system.hpp"
#include "synthetic_scene.hpp"

namespace aie::slam {
namespace {

struct LoopRun {
  Stats stats;
  double ate = 0;
  int matched = 0;
};

LoopRun run(const test::SyntheticRoom& scene, const std::vector<StampedPose>& truth, const Config& config) {
  const auto camera = test::test_camera();
  System slam(camera, config);
  for (const auto& p : truth) slam.track(scene.render(camera, p.T_world_cam), p.timestamp);
  slam.shutdown();
  LoopRun r;
  r.stats = slam.stats();
  r.ate = test::ate_rms_sim3(slam.trajectory(), truth, &r.matched);
  return r;
}

std::string text(const LoopRun& r) {
  char buf[320];
  int aborted = 0, frames_during = 0;
  for (const auto& g : r.stats.global_bas) {
    aborted += g.aborted ? 1 : 0;
    frames_during += g.frames_during;
  }
  std::snprintf(buf, sizeof buf,
                "ATE %.4f over %d frames, %d keyframes, %d maps, %zu loops (%d refused), %zu collapses, %zu global BAs "
                "(%d aborted, %d frames tracked meanwhile)",
                r.ate, r.matched, r.stats.keyframes, r.stats.maps, r.stats.loops.size(), r.stats.loops_refused,
                r.stats.collapses.size(), r.stats.global_bas.size(), aborted, frames_during);
  return buf;
}

// Two laps of a 12 s circle in the room: the second lap's start is a lap of
// drift away from the first. The room's drift is within the revisit
// search's window, which would re-use the first lap's points at once and
// leave no loop to find, so the search is off here (ORB-SLAM's local map).
TEST(LoopClosingEndToEnd, TwoLapsCloseALoopAndLowerTheAte) {
  const test::SyntheticRoom room(8, 8, 3, 7);
  const std::vector<StampedPose> truth = test::circle_trajectory(500, 20.0, 1.0, 12.0);
  Config config;
  config.deterministic = true;
  config.revisit_keyframes = 0;
  config.final_ba_iterations = 0;  // the loop's correction and its global BA alone
  const LoopRun on = run(room, truth, config);
  config.loop_global_ba = false;
  const LoopRun graph_only = run(room, truth, config);
  config.loop_closing = false;
  const LoopRun off = run(room, truth, config);
  std::printf("loop closing: %s\nno global BA: %s\nwithout:      %s\n", text(on).c_str(), text(graph_only).c_str(),
              text(off).c_str());
  ASSERT_EQ(on.stats.maps, 1);
  EXPECT_GE(on.stats.loops.size(), 1u);
  EXPECT_TRUE(off.stats.loops.empty());
  for (const auto& l : on.stats.loops) {
    EXPECT_GE(l.inliers, 20);
    EXPECT_GE(l.matches, 40);
    EXPECT_LT(l.loop_keyframe_id, l.keyframe_id);
  }
  EXPECT_LT(on.ate, off.ate);
  // The global BA after each loop ran to its end (nothing aborts it in one
  // thread) and refined what the essential graph left.
  ASSERT_EQ(on.stats.global_bas.size(), on.stats.loops.size());
  for (const auto& g : on.stats.global_bas) {
    EXPECT_FALSE(g.aborted);
    EXPECT_EQ(g.keyframes_propagated, 0);  // nothing is added while it runs
  }
  EXPECT_TRUE(graph_only.stats.global_bas.empty());
  EXPECT_LE(on.ate, graph_only.ate);
}

// The same two laps with local mapping and loop closing in their threads:
// the correction pauses local mapping and holds the map while tracking goes
// on around it, and the global BA after it runs in its own thread while
// tracking poses frames (the ThreadSanitizer pass of scripts/sanitize runs
// this one).
TEST(LoopClosingEndToEnd, ALoopClosesWhileTrackingGoesOn) {
  const test::SyntheticRoom room(8, 8, 3, 7);
  const std::vector<StampedPose> truth = test::circle_trajectory(500, 20.0, 1.0, 12.0);
  Config config;
  config.threaded = true;
  config.revisit_keyframes = 0;
  config.final_ba_iterations = 0;
  const LoopRun r = run(room, truth, config);
  std::printf("threaded: %s\n", text(r).c_str());
  EXPECT_GE(r.stats.loops.size(), 1u);
  EXPECT_EQ(r.stats.frames_lost, 0);
  EXPECT_EQ(r.stats.maps, 1);
  EXPECT_EQ(r.matched, static_cast<int>(truth.size()));
  // Local mapping makes the synchronous run's decisions on recorded data
  // (design note 0006), so only when the loop thread lands varies: the ATE
  // stays near the deterministic run's 6 mm, within twice it. (When keyframes
  // were paced by local mapping's speed, threaded runs spread over 4.5-34 mm.)
  EXPECT_LT(r.ate, 0.012);
  // A global BA after the loop updated the map while tracking went on: the
  // frames it took meanwhile were posed (none lost, above).
  int applied_with_frames = 0;
  for (const auto& g : r.stats.global_bas)
    if (!g.aborted && g.frames_during > 0) ++applied_with_frames;
  EXPECT_GE(applied_with_frames, 1);
}

// Sideways along a corridor whose wall and floor repeat every 1.2 m: every
// 1.2 m the view is the view of 1.2 m before, points and all, so the Sim(3)
// between the two places has every inlier it needs. The drift bound must
// refuse it (the look-alike place is a whole period away, after a path of one
// period), and the map must stay one undistorted map.
TEST(LoopClosingEndToEnd, ARepetitiveCorridorClosesNoLoop) {
  const double period = 1.2;
  const test::SyntheticRoom corridor = test::SyntheticRoom::repetitive_corridor(7.2, period, 5);
  const std::vector<StampedPose> truth = test::corridor_walk(400, 20, 0.25);
  Config config;
  config.deterministic = true;
  const LoopRun r = run(corridor, truth, config);
  std::printf("corridor: %s\n", text(r).c_str());
  EXPECT_TRUE(r.stats.loops.empty());
  // The test means something only if the look-alike places were matched.
  EXPECT_GT(r.stats.loops_refused, 0);
  EXPECT_EQ(r.stats.maps, 1);
  EXPECT_LT(r.ate, 0.05);
}

}  // namespace
}  // namespace aie::slam
