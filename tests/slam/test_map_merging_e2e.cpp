// Map merging end to end on the rendered room: a lap whose frames go black
// for 3 s while the camera moves on to ground it has not seen, with
// relocalisation off, starts a second map; when the camera comes back over
// the first map's ground the two are merged into one, which then holds
// nearly every frame, at an ATE within 2x that of the run without the
// blackout (the target). With local mapping and loop closing in
// their threads a merge lands while tracking goes on. In a corridor of
// look-alike places two maps that share no place are not merged.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "aie/slam/system.hpp"
#include "synthetic_scene.hpp"

namespace aie::slam {
namespace {

constexpr double kFps = 20.0;

struct MergeRun {
  Stats stats;
  std::vector<StampedPose> trajectory;
  double ate = 0;
  int posed = 0;            // frames with a pose
  int in_largest_map = 0;   // of them, in the map holding the most
  int frames_after_merge = -1;  // frames given to track() after stats() first showed a merge; -1: none did
};

// Tracks the scene along `truth`; the frames in [black_from, black_to) are black.
MergeRun run(const test::SyntheticRoom& scene, const std::vector<StampedPose>& truth, int black_from, int black_to,
             const Config& config) {
  const auto camera = test::test_camera();
  System slam(camera, config);
  std::vector<StampedPose> seen;
  int first_after_merge = -1;
  for (int i = 0; i < static_cast<int>(truth.size()); ++i) {
    // Threaded: whether the loop thread has merged by now, while frames are still coming.
    if (first_after_merge < 0 && config.threaded && !config.deterministic && !slam.stats().merges.empty())
      first_after_merge = i;
    const StampedPose& p = truth[i];
    cv::Mat image = scene.render(camera, p.T_world_cam);
    if (i >= black_from && i < black_to) {
      slam.track(cv::Mat::zeros(image.size(), image.type()), p.timestamp);
    } else {
      slam.track(image, p.timestamp);
      seen.push_back(p);
    }
  }
  slam.shutdown();
  MergeRun r;
  r.stats = slam.stats();
  r.trajectory = slam.trajectory();
  r.ate = test::ate_rms_sim3(r.trajectory, seen, &r.posed);
  std::map<uint64_t, int> per_map;
  for (const auto& p : r.trajectory) ++per_map[p.map_id];
  for (const auto& [id, n] : per_map) r.in_largest_map = std::max(r.in_largest_map, n);
  r.posed = static_cast<int>(r.trajectory.size());
  if (first_after_merge >= 0) r.frames_after_merge = static_cast<int>(truth.size()) - first_after_merge;
  return r;
}

std::string text(const MergeRun& r) {
  char buf[240];
  std::snprintf(buf, sizeof buf,
                "ATE %.4f, %d frames posed, %d in the largest map (%.1f%%), %d maps created, %zu merges (%d refused), "
                "%zu loops",
                r.ate, r.posed, r.in_largest_map, r.posed ? 100.0 * r.in_largest_map / r.posed : 0.0, r.stats.maps,
                r.stats.merges.size(), r.stats.merges_refused, r.stats.loops.size());
  std::string s = buf;
  if (r.frames_after_merge >= 0) s += ", " + std::to_string(r.frames_after_merge) + " frames tracked after the merge";
  for (const auto& m : r.stats.merges)
    s += "\n  merge at " + std::to_string(m.timestamp) + " s: keyframe " + std::to_string(m.keyframe_id) + " with " +
         std::to_string(m.merge_keyframe_id) + " (map " + std::to_string(m.merged_map_id) + " into " +
         std::to_string(m.map_id) + "), " + std::to_string(m.inliers) + " inliers, " + std::to_string(m.matches) +
         " matches, scale " + std::to_string(m.scale) + ", " + std::to_string(m.points_fused) + " fused";
  return s;
}

// 1.4 laps of a 14 s circle: frames 100-159 (5-8 s) black, so the second
// map starts at 0.57 of the lap on unseen ground; from 14 s the camera is
// back over the first map's ground (0-5 s).
TEST(MapMergingEndToEnd, ABlackoutOnUnseenGroundIsMergedIntoOneMap) {
  const test::SyntheticRoom room(8, 8, 3, 7);
  const std::vector<StampedPose> truth = test::circle_trajectory(400, kFps, 1.0, 14.0);
  Config config;
  config.deterministic = true;
  config.relocalisation_window_s = 0;  // relocalisation cannot help: a new map at once
  config.map_merging = true;
  const MergeRun whole = run(room, truth, -1, -1, config);
  const MergeRun merged = run(room, truth, 100, 160, config);
  std::printf("uninterrupted: %s\nblackout:      %s\n", text(whole).c_str(), text(merged).c_str());
  ASSERT_EQ(whole.stats.maps, 1) << text(whole);
  // (Without merging the second map holds 71% of the frames: the journal
  // docs/experiments/2026-12-24-map-merging.md.)
  ASSERT_EQ(merged.stats.maps, 2) << text(merged);
  ASSERT_EQ(merged.stats.merges.size(), 1u) << text(merged);
  const MapMerge& m = merged.stats.merges.front();
  EXPECT_GE(m.inliers, 20);
  EXPECT_GE(m.matches, 40);
  EXPECT_EQ(m.map_id, 1u);         // into the active map
  EXPECT_EQ(m.merged_map_id, 0u);  // the first one moved
  // Only once the first map's ground is in view again (it looks ahead: from ~13 s).
  EXPECT_GT(m.timestamp, 12.0);
  EXPECT_GT(m.keyframes_moved, 0);
  EXPECT_GE(merged.in_largest_map, 0.95 * merged.posed) << text(merged);
  EXPECT_GE(merged.posed, 320) << text(merged);  // of the 340 frames not black
  // Every frame in one frame: one Sim(3) aligns them all.
  EXPECT_LE(merged.ate, 2.0 * whole.ate) << text(merged) << "\nuninterrupted " << text(whole);
}

// Local mapping and loop closing in their threads (the default), on a path
// short enough for the ThreadSanitizer pass of scripts/sanitize, which runs
// this one: 3 s of the lap make the first map, the camera goes on for 1 s in
// the dark (a new map at once), then back the way it came, over the first
// map's ground. The merge pauses local mapping and holds both maps while
// tracking goes on around it; tracking's records and the keyframe database
// then follow the merged map.
TEST(MapMergingEndToEnd, AMergeLandsWhileTrackingGoesOn) {
  const test::SyntheticRoom room(8, 8, 3, 7);
  const std::vector<StampedPose> lap = test::circle_trajectory(80, kFps, 1.0, 14.0);
  std::vector<StampedPose> truth(lap.begin(), lap.end());
  truth.insert(truth.end(), lap.rbegin(), lap.rend());
  for (size_t i = 0; i < truth.size(); ++i) truth[i].timestamp = i / kFps;
  Config config;
  config.threaded = true;
  config.relocalisation_window_s = 0;
  config.map_merging = true;
  const MergeRun r = run(room, truth, 60, 80, config);
  std::printf("threaded: %s\n", text(r).c_str());
  ASSERT_EQ(r.stats.maps, 2) << text(r);
  ASSERT_EQ(r.stats.merges.size(), 1u) << text(r);
  EXPECT_EQ(r.stats.merges.front().map_id, 1u) << text(r);  // into the active map
  // Merged while frames were still coming, not at shutdown: the loop thread
  // had reported it before the last frames were given to tracking.
  EXPECT_GE(r.frames_after_merge, 1) << text(r);
  EXPECT_EQ(r.in_largest_map, r.posed) << text(r);
  EXPECT_GE(r.posed, 130) << text(r);  // of the 140 frames not black
  // One frame for all. Loose: threaded runs spread with when the merge lands
  // against tracking (3.8-5.8 mm over 9 runs); the deterministic test holds
  // the accuracy.
  EXPECT_LT(r.ate, 0.03) << text(r);
}

// The look-alike corridor of the loop-closing test (one tile repeated every
// 1.2 m on the wall and the floor), with frames 120-179 black: the second
// map starts 0.75 m on, on ground it has not seen but that looks like the
// first map's ground a period back. The maps share no place, so no merge
// is right. Every geometric check and the motion check pass the look-alike
// (594 Sim(3) inliers at scale 1.74, the ATE 1 m when it was merged); the
// ratio test over places refuses it, as the query is also verified at a
// place one period away, in the other map or in its own, with comparable
// support (docs/design/0021-map-merging.md).
TEST(MapMergingEndToEnd, ARepetitiveCorridorMergesNothing) {
  const double period = 1.2;
  const test::SyntheticRoom corridor = test::SyntheticRoom::repetitive_corridor(7.2, period, 5);
  const std::vector<StampedPose> truth = test::corridor_walk(400, kFps, 0.25);
  Config config;
  config.deterministic = true;
  config.relocalisation_window_s = 0;
  config.map_merging = true;
  const MergeRun r = run(corridor, truth, 120, 180, config);
  std::printf("corridor: %s\n", text(r).c_str());
  EXPECT_GE(r.stats.maps, 2) << text(r);
  EXPECT_TRUE(r.stats.merges.empty()) << text(r);
  // Refused, not missed: the look-alike is found and passes the other checks.
  EXPECT_GE(r.stats.merges_refused, 1) << text(r);
}

}  // namespace
}  // namespace aie::slam
