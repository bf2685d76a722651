#include <gtest/gtest.h>

#include <atomic>
#include <functional>

#include "aie/slam/module/loop_correction.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"
#include "map_fixture.hpp"

namespace aie::slam {
namespace {

using test::MapFixture;

TEST(PoseOptimization, RecoversAPerturbedPoseAndFlagsOutliers) {
  MapFixture fx;
  fx.make_points(200);
  const Eigen::Isometry3d truth = test::row_pose(3);
  Frame frame = fx.make_frame(1, truth, 0.5);
  // Every tenth match is wrong: its keypoint sits 25 px away.
  auto features = std::make_shared<Features>(*frame.features);
  for (size_t i = 0; i < fx.world_points.size(); i += 10) features->undistorted[i] += Eigen::Vector2d(25, -18);
  frame.features = features;
  for (size_t i = 0; i < fx.world_points.size(); ++i)
    frame.map_points[i] = std::make_shared<MapPoint>(i, 0, fx.world_points[i], nullptr);
  frame.T_cw = test::perturbed(truth, 0.08, 3.0, fx.rng);
  const int inliers = optimize_pose(frame);
  EXPECT_LT(test::translation_error(frame.T_cw, truth), 0.005);
  EXPECT_LT(test::rotation_error_deg(frame.T_cw, truth), 0.1);
  int flagged = 0;
  for (size_t i = 0; i < fx.world_points.size(); i += 10) flagged += frame.outlier[i];
  EXPECT_EQ(flagged, 20);
  EXPECT_GE(inliers, 170);
  EXPECT_LE(inliers, 180);
}

TEST(PoseOptimization, TooFewPointsLeaveThePoseAlone) {
  MapFixture fx;
  fx.make_points(2);
  Frame frame = fx.make_frame(1, test::row_pose(1), 0.0);
  for (size_t i = 0; i < 2; ++i) frame.map_points[i] = std::make_shared<MapPoint>(i, 0, fx.world_points[i], nullptr);
  const Eigen::Isometry3d before = frame.T_cw;
  EXPECT_EQ(optimize_pose(frame), 0);
  EXPECT_TRUE(frame.T_cw.isApprox(before));
}

// A map of `n` keyframes on a row, each seeing every point.
struct RowMap {
  MapFixture fx;
  Map map{0};
  std::vector<std::shared_ptr<KeyFrame>> keyframes;
  std::vector<std::shared_ptr<MapPoint>> points;
  // corrupt(k, features) may spoil keyframe k's observations.
  RowMap(int n, int n_points, double noise_px, const std::function<void(int, Features&)>& corrupt = {}) {
    fx.make_points(n_points);
    for (int k = 0; k < n; ++k) {
      Frame f = fx.make_frame(k, test::row_pose(k), noise_px);
      if (corrupt) {
        auto spoiled = std::make_shared<Features>(*f.features);
        corrupt(k, *spoiled);
        f.features = spoiled;
      }
      keyframes.push_back(std::make_shared<KeyFrame>(k, 0, f));
      map.add_keyframe(keyframes.back());
    }
    for (size_t i = 0; i < fx.world_points.size(); ++i) {
      auto mp = std::make_shared<MapPoint>(i, 0, fx.world_points[i], keyframes[0].get());
      for (auto& kf : keyframes) {
        kf->map_points[i] = mp;
        mp->add_observation(kf.get(), static_cast<int>(i));
      }
      mp->update_normal_and_depth();
      map.add_point(mp);
      points.push_back(mp);
    }
    for (auto& kf : keyframes) kf->update_connections();
  }
};

// Two observations of keyframe 15 are gross errors; BA must drop them.
RowMap make_row_with_outliers() {
  return RowMap(16, 150, 0.5, [](int k, Features& f) {
    if (k != 15) return;
    f.undistorted[7] += Eigen::Vector2d(30, 30);
    f.undistorted[8] += Eigen::Vector2d(-40, 10);
  });
}

TEST(LocalBundleAdjustment, RecoversPerturbedKeyframesAndPoints) {
  // The optimum for this noise: BA started from the truth.
  RowMap reference = make_row_with_outliers();
  {
    BundleAdjuster ba;
    ba.collect_local(reference.map, *reference.keyframes[15], 1);
    ba.solve(5, 10);
    ba.apply(reference.map);
  }
  RowMap row = make_row_with_outliers();  // same seed: same noise
  std::mt19937 rng(3);
  std::vector<Eigen::Isometry3d> truth;
  for (auto& kf : row.keyframes) truth.push_back(kf->T_cw);
  // The window is the last keyframe and its 12 best neighbours (ties by id:
  // keyframes 0..11); keyframes 12..14 stay fixed and hold the gauge.
  for (int k = 1; k < 12; ++k) row.keyframes[k]->T_cw = test::perturbed(truth[k], 0.03, 1.0, rng);
  row.keyframes[15]->T_cw = test::perturbed(truth[15], 0.03, 1.0, rng);
  std::normal_distribution<double> n(0, 0.02);
  for (auto& mp : row.points) mp->position += Eigen::Vector3d(n(rng), n(rng), n(rng));

  BundleAdjuster ba;
  ba.collect_local(row.map, *row.keyframes[15], 1);
  EXPECT_EQ(ba.keyframe_count(), 16u);
  ba.solve(5, 10);
  EXPECT_EQ(ba.apply(row.map), 2);
  for (int k = 0; k < 16; ++k) {
    EXPECT_LT(test::translation_error(row.keyframes[k]->T_cw, reference.keyframes[k]->T_cw), 0.001) << "keyframe " << k;
    EXPECT_LT(test::rotation_error_deg(row.keyframes[k]->T_cw, reference.keyframes[k]->T_cw), 0.01) << "keyframe " << k;
    EXPECT_LT(test::translation_error(row.keyframes[k]->T_cw, truth[k]), 0.015) << "keyframe " << k;
  }
  double worst = 0;
  for (size_t i = 0; i < row.points.size(); ++i) worst = std::max(worst, (row.points[i]->position - row.fx.world_points[i]).norm());
  EXPECT_LT(worst, 0.1);
  EXPECT_EQ(row.keyframes[15]->map_points[7], nullptr);
  EXPECT_EQ(row.keyframes[15]->map_points[8], nullptr);
  EXPECT_EQ(row.points[7]->observations.count(15), 0u);
}

TEST(LocalBundleAdjustment, AnAbortFlagStopsItAndALoweredOneChangesNothing) {
  auto perturb = [](RowMap& row) {
    std::mt19937 rng(3);
    for (int k = 1; k < 12; ++k) row.keyframes[k]->T_cw = test::perturbed(row.keyframes[k]->T_cw, 0.03, 1.0, rng);
  };
  // Raised before the solve (a keyframe is already waiting): nothing moves.
  RowMap raised = make_row_with_outliers();
  perturb(raised);
  const Eigen::Isometry3d before = raised.keyframes[5]->T_cw;
  std::atomic<bool> flag{true};
  BundleAdjuster cut;
  cut.collect_local(raised.map, *raised.keyframes[15], 1);
  EXPECT_FALSE(cut.solve(5, 10, &flag));
  EXPECT_EQ(cut.apply(raised.map), 0);
  EXPECT_TRUE(raised.keyframes[5]->T_cw.isApprox(before));
  // Never raised: the same result as a solve without a flag.
  RowMap plain = make_row_with_outliers(), flagged = make_row_with_outliers();
  perturb(plain);
  perturb(flagged);
  BundleAdjuster a, b;
  a.collect_local(plain.map, *plain.keyframes[15], 1);
  b.collect_local(flagged.map, *flagged.keyframes[15], 1);
  flag = false;
  a.solve(5, 10);
  EXPECT_TRUE(b.solve(5, 10, &flag));
  a.apply(plain.map);
  b.apply(flagged.map);
  for (int k = 0; k < 16; ++k) EXPECT_TRUE(plain.keyframes[k]->T_cw.matrix() == flagged.keyframes[k]->T_cw.matrix()) << k;
  EXPECT_GT(test::translation_error(plain.keyframes[5]->T_cw, before), 0.005);  // and it did move
}

TEST(GlobalBundleAdjustment, KeepsTheOriginFixed) {
  RowMap row(3, 100, 0.3);
  const Eigen::Isometry3d origin = row.keyframes[0]->T_cw;
  std::mt19937 rng(4);
  row.keyframes[2]->T_cw = test::perturbed(row.keyframes[2]->T_cw, 0.01, 0.5, rng);
  BundleAdjuster ba;
  ba.collect_global(row.map);
  ba.solve(20, 0);
  ba.apply(row.map);
  EXPECT_TRUE(row.keyframes[0]->T_cw.isApprox(origin));
}

// The global BA after a loop is solved from a copy while tracking goes on: a
// keyframe and a point made after the copy are not in it, and the update must
// move them with their parent (reference) keyframe, so that they keep their
// place relative to it (ORB-SLAM's mTcwBefGBA); otherwise they stay in the
// frame the BA moved the map out of.
TEST(GlobalBundleAdjustment, WhatWasAddedMeanwhileFollowsItsParent) {
  RowMap row(4, 120, 0.3);
  std::mt19937 rng(6);
  for (int k = 2; k < 4; ++k) row.keyframes[k]->T_cw = test::perturbed(row.keyframes[k]->T_cw, 0.02, 0.5, rng);
  BundleAdjuster ba;
  ba.collect_global(row.map);
  // Meanwhile: keyframe 4, a child of keyframe 3, and a point it made.
  KeyFrame& parent = *row.keyframes[3];
  auto child = std::make_shared<KeyFrame>(4, 0, row.fx.make_frame(4, test::row_pose(4), 0));
  child->T_cw = test::row_pose(4) * test::row_pose(3).inverse() * parent.T_cw;
  child->parent = row.keyframes[3];
  parent.children[child->id] = child.get();
  row.map.add_keyframe(child);
  auto point = std::make_shared<MapPoint>(1000, 0, child->T_cw.inverse() * Eigen::Vector3d(0.1, -0.2, 5.0), child.get());
  child->map_points[0] = point;
  point->add_observation(child.get(), 0);
  point->update_normal_and_depth();
  row.map.add_point(point);
  const Eigen::Isometry3d parent_before = parent.T_cw, child_in_parent = child->T_cw * parent.T_cw.inverse();
  const Eigen::Vector3d point_in_child = child->T_cw * point->position;

  ba.solve(5, 10);
  const GlobalBaUpdate u = apply_global_ba(row.map, ba);
  EXPECT_EQ(u.keyframes_propagated, 1);
  EXPECT_EQ(u.points_propagated, 1);
  EXPECT_GT(test::translation_error(parent.T_cw, parent_before), 0.005);  // the BA moved the parent
  EXPECT_TRUE((child->T_cw * parent.T_cw.inverse()).isApprox(child_in_parent, 1e-9));
  EXPECT_TRUE((child->T_cw * point->position).isApprox(point_in_child, 1e-9));
  EXPECT_EQ(row.map.corrections, 1u);  // the map-health monitor compares no keyframes across it
}

}  // namespace
}  // namespace aie::slam
