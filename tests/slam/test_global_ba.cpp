// The global BA after a loop, in its thread, on a map of known geometry: what
// happens when a new loop or merge stops it (the abort), or moves the map
// under it, at the moment a real run only gets by chance (the copy solved but
// not yet written back). The map must be either all the BA's or untouched,
// lose nothing, record the BA as aborted, and take the next BA whole.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>

#include "aie/slam/data/map.hpp"
#include "aie/slam/module/global_ba.hpp"
#include "aie/slam/module/local_mapping.hpp"
#include "aie/slam/module/loop_correction.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"
#include "map_fixture.hpp"

namespace aie::slam {
namespace {

constexpr int kKeyframes = 8;
constexpr int kPoints = 120;

// A row of keyframes seeing every point, the poses off the truth by a few
// centimetres (a loop's correction leaves such an error), so that a BA moves
// every keyframe but the first (fixed). The same every time it is built.
struct RowMap {
  test::MapFixture fx;
  std::shared_ptr<Map> map = std::make_shared<Map>(0);
  RowMap() {
    fx.make_points(kPoints);
    MapLock lock(map->mutex);
    std::vector<std::shared_ptr<KeyFrame>> keyframes;
    for (int k = 0; k < kKeyframes; ++k) {
      keyframes.push_back(std::make_shared<KeyFrame>(k, 0, fx.make_frame(k, test::row_pose(k), 0.5)));
      if (k > 0) {
        keyframes[k]->parent = keyframes[k - 1];
        keyframes[k - 1]->children[k] = keyframes[k].get();
      }
    }
    for (auto& kf : keyframes) map->add_keyframe(kf);
    for (int i = 0; i < kPoints; ++i) {
      auto mp = std::make_shared<MapPoint>(i, 0, fx.world_points[i], keyframes[0].get());
      for (auto& kf : keyframes) {
        kf->map_points[i] = mp;
        mp->add_observation(kf.get(), i);
      }
      mp->update_normal_and_depth();
      map->add_point(mp);
    }
    for (auto& kf : keyframes) kf->update_connections();
    std::mt19937 rng(11);
    for (int k = 1; k < kKeyframes; ++k) keyframes[k]->T_cw = test::perturbed(keyframes[k]->T_cw, 0.03, 0.5, rng);
  }
};

// Every pose and point of a map, by id.
struct Snapshot {
  std::map<uint64_t, Eigen::Matrix4d> poses;
  std::map<uint64_t, Eigen::Vector3d> points;
};

Snapshot snapshot(Map& map) {
  MapLock lock(map.mutex);
  Snapshot s;
  for (const auto& [id, kf] : map.keyframes()) s.poses[id] = kf->T_cw.matrix();
  for (const auto& [id, mp] : map.points()) s.points[id] = mp->position;
  return s;
}

// How many of `a`'s poses and points are bit-identical to `b`'s (ids in both).
std::pair<int, int> same(const Snapshot& a, const Snapshot& b) {
  int poses = 0, points = 0;
  for (const auto& [id, T] : a.poses)
    if (auto it = b.poses.find(id); it != b.poses.end() && it->second == T) ++poses;
  for (const auto& [id, X] : a.points)
    if (auto it = b.points.find(id); it != b.points.end() && it->second == X) ++points;
  return {poses, points};
}

uint64_t corrections(Map& map) {
  MapLock lock(map.mutex);
  return map.corrections;
}

bool all_finite(const Snapshot& s) {
  for (const auto& [id, T] : s.poses)
    if (!T.allFinite()) return false;
  for (const auto& [id, X] : s.points)
    if (!X.allFinite()) return false;
  return true;
}

// What the BA makes of the map as it stands, solved in this thread on a copy
// built the same way (Ceres on one thread is deterministic).
Snapshot solved(RowMap& row) {
  BundleAdjuster ba;
  {
    MapLock lock(row.map->mutex);
    ba.collect_global(*row.map);
  }
  ba.solve(5, 10);
  {
    MapLock lock(row.map->mutex);
    apply_global_ba(*row.map, ba);
  }
  return snapshot(*row.map);
}

// The BA's threads as the system has them: local mapping's (idle, so that the
// update's pause returns) and the BA's own.
struct Threads {
  Config config;
  StepTimes times;
  Atlas atlas;
  LocalMapping local_mapping;
  GlobalBaRunner runner;
  explicit Threads(const Config& c = Config())
      : config(c), local_mapping(config, atlas, times), runner(config, times, local_mapping) {
    local_mapping.start_thread();
  }
};

// A keyframe and a point made meanwhile (tracking and local mapping go on
// while the BA solves), hung from the last keyframe.
void add_keyframe_meanwhile(RowMap& row) {
  MapLock lock(row.map->mutex);
  const auto& last = row.map->keyframes().rbegin()->second;
  auto kf = std::make_shared<KeyFrame>(kKeyframes, 0, row.fx.make_frame(kKeyframes, test::row_pose(kKeyframes), 0));
  kf->T_cw = test::row_pose(kKeyframes) * test::row_pose(kKeyframes - 1).inverse() * last->T_cw;
  kf->parent = last;
  last->children[kf->id] = kf.get();
  row.map->add_keyframe(kf);
  // Where the keyframe's keypoint 0 puts it, at world point 0's depth.
  const Eigen::Vector3d in_camera = test::row_pose(kKeyframes) * row.fx.world_points[0];
  auto mp = std::make_shared<MapPoint>(1000, 0, kf->T_cw.inverse() * in_camera, kf.get());
  kf->map_points[0] = mp;
  mp->add_observation(kf.get(), 0);
  mp->update_normal_and_depth();
  row.map->add_point(mp);
}

TEST(GlobalBaRunner, ALoopArrivingBeforeTheUpdateAbortsItAndTheNextOneIsApplied) {
  RowMap row, reference;
  const Snapshot before = snapshot(*row.map);
  const Snapshot ba_result = solved(reference);
  ASSERT_EQ(same(before, ba_result).first, 1);  // the BA moves every keyframe but the fixed first one

  Threads t;
  t.runner.hold_at(GlobalBaRunner::HoldPoint::before_update);
  t.runner.start(row.map, 1.0);
  t.runner.wait_until_held();  // solved, not written back
  add_keyframe_meanwhile(row);
  // What the loop thread does when the next loop (or a merge) is found.
  EXPECT_TRUE(t.runner.stop(true));
  const Snapshot aborted = snapshot(*row.map);
  // None of the BA's result: every pose and point as before, and what was
  // added meanwhile kept where it was made.
  EXPECT_EQ(aborted.poses.size(), kKeyframes + 1u);
  EXPECT_EQ(aborted.points.size(), kPoints + 1u);
  EXPECT_EQ(same(before, aborted), std::make_pair(kKeyframes, kPoints));
  EXPECT_TRUE(all_finite(aborted));
  EXPECT_EQ(corrections(*row.map), 0u);
  ASSERT_EQ(t.runner.events().size(), 1u);
  EXPECT_TRUE(t.runner.events()[0].aborted);
  EXPECT_EQ(t.runner.events()[0].keyframes, kKeyframes);
  EXPECT_EQ(t.runner.events()[0].keyframes_propagated, 0);

  // The next loop's BA runs through and is applied whole: every pose and
  // point of the copy it took is the BA's.
  RowMap next_reference;
  add_keyframe_meanwhile(next_reference);
  const Snapshot next_result = solved(next_reference);
  t.runner.start(row.map, 2.0);
  EXPECT_FALSE(t.runner.stop(false));
  const Snapshot applied = snapshot(*row.map);
  EXPECT_EQ(same(next_result, applied), std::make_pair(kKeyframes + 1, kPoints + 1));
  EXPECT_EQ(same(before, applied).first, 1);
  EXPECT_TRUE(all_finite(applied));
  EXPECT_EQ(corrections(*row.map), 1u);
  ASSERT_EQ(t.runner.events().size(), 2u);
  EXPECT_FALSE(t.runner.events()[1].aborted);
  EXPECT_EQ(t.runner.events()[1].keyframes, kKeyframes + 1);
}

TEST(GlobalBaRunner, AnAbortBeforeTheSolveLeavesTheMapAlone) {
  RowMap row;
  const Snapshot before = snapshot(*row.map);
  Threads t;
  t.runner.hold_at(GlobalBaRunner::HoldPoint::before_solve);
  t.runner.start(row.map, 1.0);
  t.runner.wait_until_held();
  EXPECT_TRUE(t.runner.stop(true));
  EXPECT_EQ(same(before, snapshot(*row.map)), std::make_pair(kKeyframes, kPoints));
  ASSERT_EQ(t.runner.events().size(), 1u);
  EXPECT_TRUE(t.runner.events()[0].aborted);
}

// A loop in another map (tracking left the BA's map and started a new one)
// moves nothing of the BA's map: its BA ends and is applied rather than
// dropped. A correction of its own map (here a merge's second map) aborts it.
TEST(GlobalBaRunner, ACorrectionOfAnotherMapLetsItEndAndBeApplied) {
  RowMap row, reference;
  const Snapshot ba_result = solved(reference);
  Threads t;
  Map other(1);
  t.runner.hold_at(GlobalBaRunner::HoldPoint::before_solve);
  t.runner.start(row.map, 1.0);
  t.runner.wait_until_held();
  bool aborted = true;
  // From the loop thread, as the system calls it; the hold is released once
  // the stop is under way, so an abort (wrongly) sent would reach the solve.
  std::thread loop_thread([&] { aborted = t.runner.stop_before_moving(&other); });
  t.runner.release();
  loop_thread.join();
  EXPECT_FALSE(aborted);
  EXPECT_EQ(same(ba_result, snapshot(*row.map)), std::make_pair(kKeyframes, kPoints));
  ASSERT_EQ(t.runner.events().size(), 1u);
  EXPECT_FALSE(t.runner.events()[0].aborted);

  t.runner.hold_at(GlobalBaRunner::HoldPoint::before_solve);
  t.runner.start(row.map, 2.0);
  t.runner.wait_until_held();
  EXPECT_TRUE(t.runner.stop_before_moving(&other, row.map.get()));
  ASSERT_EQ(t.runner.events().size(), 2u);
  EXPECT_TRUE(t.runner.events()[1].aborted);
  EXPECT_FALSE(t.runner.stop_before_moving(row.map.get()));  // none runs
}

// A merge found, the BA stopped, and then refused under the lock (a keyframe
// culled meanwhile): nothing moved the map, so the loop's BA runs again and
// the map takes it whole, rather than keeping the essential graph's alone.
TEST(GlobalBaRunner, AnAbortForNothingIsStartedAgain) {
  RowMap row, reference;
  const Snapshot ba_result = solved(reference);
  Threads t;
  t.runner.hold_at(GlobalBaRunner::HoldPoint::before_update);
  t.runner.start(row.map, 1.0);
  t.runner.wait_until_held();
  ASSERT_TRUE(t.runner.stop(true));
  t.runner.restart_aborted();
  EXPECT_FALSE(t.runner.stop(false));
  EXPECT_EQ(same(ba_result, snapshot(*row.map)), std::make_pair(kKeyframes, kPoints));
  ASSERT_EQ(t.runner.events().size(), 2u);
  EXPECT_TRUE(t.runner.events()[0].aborted);
  EXPECT_FALSE(t.runner.events()[1].aborted);
  EXPECT_EQ(t.runner.events()[1].timestamp, 1.0);  // the same loop's
  t.runner.restart_aborted();  // nothing aborted since: nothing started
  EXPECT_FALSE(t.runner.stop(true));
  EXPECT_EQ(t.runner.events().size(), 2u);
}

// A correction that reaches the map while the BA solves, without stopping it
// first (what the corrections check guards against): the BA's result is of
// the map before, and must not be written over the correction.
TEST(GlobalBaRunner, AMapMovedUnderItDropsItsResult) {
  RowMap row;
  Threads t;
  t.runner.hold_at(GlobalBaRunner::HoldPoint::before_update);
  t.runner.start(row.map, 1.0);
  t.runner.wait_until_held();
  {
    // As correct_loop or merge_maps would: every keyframe and point moved.
    MapLock lock(row.map->mutex);
    Eigen::Isometry3d shift = Eigen::Isometry3d::Identity();
    shift.translation() = Eigen::Vector3d(0.05, 0, 0);
    for (const auto& [id, kf] : row.map->keyframes()) kf->T_cw = kf->T_cw * shift.inverse();
    for (const auto& [id, mp] : row.map->points()) mp->position = shift * mp->position;
    ++row.map->corrections;
  }
  const Snapshot corrected = snapshot(*row.map);
  t.runner.release();
  t.runner.stop(false);
  EXPECT_EQ(same(corrected, snapshot(*row.map)), std::make_pair(kKeyframes, kPoints));
  EXPECT_EQ(corrections(*row.map), 1u);
  ASSERT_EQ(t.runner.events().size(), 1u);
  EXPECT_TRUE(t.runner.events()[0].aborted);
}

// Synchronous (the deterministic mode): a hold never stops it, since no other
// thread could release it, and it is applied within start().
TEST(GlobalBaRunner, SynchronousItIsAppliedAtOnce) {
  RowMap row, reference;
  const Snapshot ba_result = solved(reference);
  Config config;
  config.deterministic = true;
  Threads t(config);
  t.runner.hold_at(GlobalBaRunner::HoldPoint::before_update);
  t.runner.start(row.map, 1.0);
  EXPECT_EQ(same(ba_result, snapshot(*row.map)), std::make_pair(kKeyframes, kPoints));
  ASSERT_EQ(t.runner.events().size(), 1u);
  EXPECT_FALSE(t.runner.events()[0].aborted);
}

}  // namespace
}  // namespace aie::slam
