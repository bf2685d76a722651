// Map merging on two maps of one place with exact geometry: the second map
// is the same place in another frame and scale (as a monocular map started
// after a loss is), so the merge must bring its keyframes onto the first's,
// fuse every duplicated point and leave one map and one spanning tree.
#include <gtest/gtest.h>

#include <random>

#include "aie/slam/data/map.hpp"
#include "aie/slam/module/map_merge.hpp"
#include "map_fixture.hpp"

namespace aie::slam {
namespace {

using test::MapFixture;

constexpr int kPoints = 150;
constexpr int kKeyframes = 5;

// The world's points seen by keyframes at `poses` (world->camera in the
// map's own frame, where point i is at S_mw * world point i), each keypoint
// with the world point's own descriptor so that matching can tell them apart.
struct PlaceMap {
  std::shared_ptr<Map> map;
  std::vector<std::shared_ptr<KeyFrame>> keyframes;
  std::vector<std::shared_ptr<MapPoint>> points;
};

PlaceMap make_map(MapFixture& fx, uint64_t map_id, uint64_t first_id, const std::vector<int>& rows, const Sim3& S_mw,
                  const cv::Mat& descriptors) {
  PlaceMap m;
  m.map = std::make_shared<Map>(map_id);
  for (size_t k = 0; k < rows.size(); ++k) {
    Frame f = fx.make_frame(first_id + k, test::row_pose(rows[k]), 0.0);
    auto features = std::make_shared<Features>(*f.features);
    features->descriptors = descriptors.clone();
    f.features = features;
    // The same camera in the map's frame: S_cm = S_cw * S_mw^-1, as a rigid pose in the map's scale.
    f.T_cw = (Sim3(test::row_pose(rows[k])) * S_mw.inverse()).rigid();
    m.keyframes.push_back(std::make_shared<KeyFrame>(first_id + k, map_id, f));
    m.map->add_keyframe(m.keyframes.back());
  }
  for (int i = 0; i < kPoints; ++i) {
    auto mp = std::make_shared<MapPoint>(first_id * 1000 + i, map_id, S_mw * fx.world_points[i], m.keyframes[0].get());
    for (auto& kf : m.keyframes) {
      kf->map_points[i] = mp;
      mp->add_observation(kf.get(), i);
    }
    mp->update_normal_and_depth();
    mp->compute_distinctive_descriptor();
    m.map->add_point(mp);
    m.points.push_back(mp);
  }
  for (auto& kf : m.keyframes) kf->update_connections();
  return m;
}

TEST(MapMerge, TwoMapsOfOnePlaceBecomeOneWithTheDuplicatesFused) {
  MapFixture fx;
  fx.make_points(kPoints);
  std::mt19937 rng(3);
  cv::Mat descriptors(kPoints, 32, CV_8U);
  cv::randu(descriptors, 0, 256);
  // The first map in the world's frame; the second sees rows 3..7 in a frame
  // rotated, shifted and at 0.4 of the scale.
  const Sim3 S_bw(0.4, Eigen::AngleAxisd(0.5, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix(),
                  Eigen::Vector3d(0.3, -0.2, 1.1));
  PlaceMap a = make_map(fx, 0, 0, {0, 1, 2, 3, 4}, Sim3(), descriptors);
  PlaceMap b = make_map(fx, 1, 10, {3, 4, 5, 6, 7}, S_bw, descriptors);
  KeyFrame& current = *a.keyframes.back();  // row 4
  LoopMatch match;
  match.loop_keyframe = b.keyframes[1];  // row 4 too
  match.loop_map = b.map;
  // The current camera's pose in b's frame, as the Sim(3) search gives it.
  match.S_cw = Sim3(current.T_cw) * S_bw.inverse();
  match.matches = b.points;
  match.loop_points = b.points;
  match.sim3_inliers = match.matches_total = kPoints;

  LoopEdges edges;
  MapPairLock both(a.map->mutex, a.map->id, b.map->mutex, b.map->id);
  const MapMergeResult r = merge_maps(*a.map, *b.map, current, match, edges);

  EXPECT_NEAR(r.scale, 1.0 / 0.4, 1e-9);
  EXPECT_EQ(r.keyframes_moved, kKeyframes);
  EXPECT_EQ(r.points_moved, kPoints);
  EXPECT_TRUE(b.map->keyframes().empty());
  EXPECT_TRUE(b.map->points().empty());
  // Counts conserved, less the fused duplicates; and every duplicate was fused.
  EXPECT_EQ(a.map->keyframes().size(), 2u * kKeyframes);
  EXPECT_EQ(static_cast<int>(a.map->points().size()), 2 * kPoints - r.points_fused);
  EXPECT_EQ(r.points_fused, kPoints);
  // b's keyframes are where the world has them, and see a's points.
  for (size_t k = 0; k < b.keyframes.size(); ++k) {
    const KeyFrame& kf = *b.keyframes[k];
    EXPECT_LT(test::translation_error(kf.T_cw, test::row_pose(3 + static_cast<int>(k))), 1e-6) << "keyframe " << kf.id;
    EXPECT_LT(test::rotation_error_deg(kf.T_cw, test::row_pose(3 + static_cast<int>(k))), 1e-6) << "keyframe " << kf.id;
    int seen = 0;
    for (const auto& mp : kf.map_points) seen += mp && !mp->bad && mp->observations.count(0) ? 1 : 0;
    EXPECT_EQ(seen, kPoints) << "keyframe " << kf.id;
  }
  for (const auto& [pid, mp] : a.map->points()) {
    const int i = static_cast<int>(pid % 1000);
    EXPECT_LT((mp->position - fx.world_points[i]).norm(), 1e-6) << "point " << pid;
  }
  // One spanning tree: only a's first keyframe has no parent, and every
  // keyframe reaches it.
  for (const auto& [kid, kf] : a.map->keyframes()) {
    const KeyFrame* k = kf.get();
    int steps = 0;
    while (k->parent && steps < 100) k = k->parent.get(), ++steps;
    EXPECT_EQ(k->id, a.keyframes.front()->id) << "keyframe " << kid;
  }
  EXPECT_EQ(edges.count(edge_key(current.id, match.loop_keyframe->id)), 1u);
}

// The frames recorded in the merged map: their poses relative to their
// reference keyframe, and a culled keyframe's relative to its parent, are
// in the old scale, and rescaling them keeps each where its keyframe went.
TEST(MapMerge, ACulledKeyframesChainIsRescaledOnce) {
  MapFixture fx;
  Frame f = fx.make_frame(0, test::row_pose(0), 0.0);
  auto parent = std::make_shared<KeyFrame>(0, 1, f);
  auto culled = std::make_shared<KeyFrame>(1, 1, f);
  auto culled2 = std::make_shared<KeyFrame>(2, 1, f);
  MapMutex mutex;  // the role only: these keyframes are in no map
  MapLock lock(mutex);
  culled->bad = culled2->bad = true;
  culled->parent = parent;
  culled2->parent = culled;
  culled->T_c_parent_at_cull.translation() = Eigen::Vector3d(1, 0, 0);
  culled2->T_c_parent_at_cull.translation() = Eigen::Vector3d(0, 1, 0);
  rescale_culled_chain({culled2, culled, parent}, 2.0);
  EXPECT_EQ(culled->T_c_parent_at_cull.translation(), Eigen::Vector3d(2, 0, 0));
  EXPECT_EQ(culled2->T_c_parent_at_cull.translation(), Eigen::Vector3d(0, 2, 0));
  EXPECT_EQ(parent->T_c_parent_at_cull.translation(), Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace aie::slam
