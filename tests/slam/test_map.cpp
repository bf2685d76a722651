#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <thread>

#include "aie/slam/data/map.hpp"
#include "aie/slam/feature/orb_matcher.hpp"
#include "aie/slam/module/local_mapping.hpp"
#include "aie/slam/module/tracking.hpp"
#include "aie/slam/timing.hpp"
#include "map_fixture.hpp"

namespace aie::slam {
namespace {

using test::MapFixture;

// Keyframes 0..n-1 on a row; point i is seen by the keyframes `seen_by(i)` returns.
struct SmallMap {
  MapFixture fx;
  Map map{0};
  std::vector<std::shared_ptr<KeyFrame>> keyframes;
  std::vector<std::weak_ptr<MapPoint>> points;
  SmallMap(int n, int n_points, const std::function<std::vector<int>(int)>& seen_by,
           const std::function<int(int)>& level_of_keyframe = [](int) { return 0; }) {
    fx.make_points(n_points);
    for (int k = 0; k < n; ++k) {
      keyframes.push_back(std::make_shared<KeyFrame>(k, 0, fx.make_frame(k, test::row_pose(k), 0.0, level_of_keyframe(k))));
      map.add_keyframe(keyframes.back());
    }
    for (int i = 0; i < n_points; ++i) {
      const std::vector<int> kfs = seen_by(i);
      auto mp = std::make_shared<MapPoint>(i, 0, fx.world_points[i], keyframes[kfs.front()].get());
      for (int k : kfs) {
        keyframes[k]->map_points[i] = mp;
        mp->add_observation(keyframes[k].get(), i);
      }
      mp->update_normal_and_depth();
      map.add_point(mp);
      points.push_back(mp);
    }
    for (auto& kf : keyframes) kf->update_connections();
  }
};

TEST(Map, CovisibilityAndSpanningTreeFollowSharedPoints) {
  // Points 0..59 seen by 0,1,2; 60..79 by 2,3.
  SmallMap m(4, 80, [](int i) { return i < 60 ? std::vector<int>{0, 1, 2} : std::vector<int>{2, 3}; });
  EXPECT_EQ(m.keyframes[1]->covisibility.at(0).second, 60);
  EXPECT_EQ(m.keyframes[2]->covisibility.at(3).second, 20);
  EXPECT_EQ(m.keyframes[0]->covisibility.count(3), 0u);
  EXPECT_EQ(m.keyframes[3]->parent, m.keyframes[2]);
  EXPECT_EQ(m.keyframes[1]->parent, m.keyframes[0]);
  const auto best = m.keyframes[2]->best_covisibles(-1);
  ASSERT_EQ(best.size(), 3u);
  EXPECT_EQ(best[0]->id, 0u);  // weight 60, tie with 1 broken by id
  EXPECT_EQ(best[2]->id, 3u);
}

TEST(Map, ErasingAKeyframeUpdatesEveryReferenceAndFreesIt) {
  // 0..39: keyframes 1, 2; 40..79: 0, 1, 2, 3; 80..99: 2, 3 (so 3's parent is 2, 2's is 1).
  SmallMap m(4, 100, [](int i) {
    if (i < 40) return std::vector<int>{1, 2};
    if (i < 80) return std::vector<int>{0, 1, 2, 3};
    return std::vector<int>{2, 3};
  });
  std::weak_ptr<KeyFrame> weak = m.keyframes[2];
  KeyFrame* kf2 = m.keyframes[2].get();
  ASSERT_EQ(m.keyframes[3]->parent.get(), kf2);
  m.keyframes[2].reset();
  m.map.erase_keyframe(kf2);
  EXPECT_EQ(m.map.keyframes().size(), 3u);
  EXPECT_EQ(m.map.keyframes_culled, 1);
  // Points left with one observation are gone, the others lost just that one.
  for (int i = 0; i < 100; ++i) EXPECT_EQ(m.points[i].expired(), i < 40 || i >= 80) << i;
  EXPECT_EQ(m.map.points().size(), 40u);
  for (const auto& [pid, mp] : m.map.points()) {
    EXPECT_EQ(mp->observations.count(2), 0u);
    EXPECT_EQ(mp->observations.size(), 3u);
  }
  for (const auto& [kid, kf] : m.map.keyframes()) EXPECT_EQ(kf->covisibility.count(2), 0u);
  // Its child moved to its parent, and the keyframe itself is freed.
  EXPECT_EQ(m.keyframes[3]->parent, m.keyframes[1]);
  EXPECT_EQ(m.keyframes[1]->children.count(3), 1u);
  EXPECT_TRUE(weak.expired());
}

TEST(Map, TheOriginKeyframeIsNeverErased) {
  SmallMap m(3, 50, [](int) { return std::vector<int>{0, 1, 2}; });
  m.map.erase_keyframe(m.keyframes[0].get());
  EXPECT_FALSE(m.keyframes[0]->bad);
  EXPECT_EQ(m.map.keyframes().size(), 3u);
}

TEST(Map, ACulledKeyframeKeepsFollowingItsParent) {
  SmallMap m(3, 50, [](int) { return std::vector<int>{0, 1, 2}; });
  auto kf2 = m.keyframes[2];
  const Eigen::Isometry3d before = kf2->T_cw;
  ASSERT_EQ(kf2->parent, m.keyframes[0]);
  m.map.erase_keyframe(kf2.get());
  EXPECT_TRUE(kf2->pose_cw().isApprox(before));
  // The parent moves (say, by BA): the culled keyframe moves rigidly with it.
  Eigen::Isometry3d shift = Eigen::Isometry3d::Identity();
  shift.translation() = Eigen::Vector3d(0.1, 0, 0);
  m.keyframes[0]->T_cw = m.keyframes[0]->T_cw * shift;
  EXPECT_TRUE(kf2->pose_cw().isApprox(before * shift));
}

TEST(Map, ACulledKeyframeFreesItsFeaturesButTheTrajectoryStillFollowsIt) {
  // Points 0..29 seen by 0, 1, 2, 3; 30..49 by 1, 2; 50..79 by 0, 1: keyframe 2's
  // parent is 1, 1's is 0.
  SmallMap m(4, 80, [](int i) {
    if (i < 30) return std::vector<int>{0, 1, 2, 3};
    if (i < 50) return std::vector<int>{1, 2};
    return std::vector<int>{0, 1};
  });
  auto kf2 = m.keyframes[2];  // as a trajectory record would hold it
  ASSERT_EQ(kf2->parent, m.keyframes[1]);
  ASSERT_EQ(m.keyframes[1]->parent, m.keyframes[0]);
  std::weak_ptr<const Features> features = kf2->features;
  ASSERT_FALSE(features.expired());
  ASSERT_EQ(kf2->map_points.size(), 80u);
  const Eigen::Isometry3d before = kf2->T_cw;
  m.map.erase_keyframe(kf2.get());
  // Features, descriptors, point slots and edges are released...
  EXPECT_TRUE(features.expired());
  EXPECT_EQ(kf2->features, nullptr);
  EXPECT_EQ(kf2->size(), 0u);
  EXPECT_TRUE(kf2->map_points.empty());
  EXPECT_EQ(kf2->map_points.capacity(), 0u);
  EXPECT_TRUE(kf2->covisibility.empty());
  for (const auto& [pid, mp] : m.map.points()) EXPECT_EQ(mp->observations.count(2), 0u);
  // ...and the pose still reconstructs through the parent, also after the
  // parent is culled in turn and the grandparent moves.
  ASSERT_NE(kf2->parent, nullptr);
  EXPECT_TRUE(kf2->pose_cw().isApprox(before));
  std::weak_ptr<const Features> parent_features = m.keyframes[1]->features;
  m.map.erase_keyframe(m.keyframes[1].get());
  EXPECT_TRUE(parent_features.expired());
  EXPECT_TRUE(kf2->pose_cw().isApprox(before));
  Eigen::Isometry3d shift = Eigen::Isometry3d::Identity();
  shift.translation() = Eigen::Vector3d(0, 0.2, 0);
  m.keyframes[0]->T_cw = m.keyframes[0]->T_cw * shift;
  EXPECT_TRUE(kf2->pose_cw().isApprox(before * shift));
}

TEST(Map, ErasingAPointClearsItsSlotsAndFreesIt) {
  SmallMap m(3, 10, [](int) { return std::vector<int>{0, 1, 2}; });
  MapPoint* p = m.points[4].lock().get();
  m.map.erase_point(p);
  EXPECT_TRUE(m.points[4].expired());
  for (const auto& kf : m.keyframes) EXPECT_EQ(kf->map_points[4], nullptr);
  EXPECT_EQ(m.map.points().size(), 9u);
}

TEST(Map, ReplacingAPointMergesObservations) {
  // Point 0 seen by 0, 1; point 1 seen by 2 (and 1 at another keypoint).
  SmallMap m(3, 2, [](int i) { return i == 0 ? std::vector<int>{0, 1} : std::vector<int>{1, 2}; });
  auto keep = m.points[0].lock();
  m.map.replace_point(m.points[1].lock().get(), keep);
  EXPECT_TRUE(m.points[1].expired());
  EXPECT_EQ(keep->observations.size(), 3u);  // 0, 1 (its own slot) and 2
  EXPECT_EQ(m.keyframes[2]->map_points[1], keep);
  EXPECT_EQ(m.keyframes[1]->map_points[1], nullptr);  // keyframe 1 already saw `keep` elsewhere
}

TEST(KeyframeCulling, RedundantWhenOthersSeeNinetyPercentAtTheSameScale) {
  // Keyframe 1's points are all seen by 0, 2, 3 and 4.
  SmallMap m(5, 60, [](int) { return std::vector<int>{0, 1, 2, 3, 4}; });
  EXPECT_TRUE(is_redundant_keyframe(*m.keyframes[1]));
}

TEST(KeyframeCulling, NotRedundantWhenOnlyTwoOthersSeeThePoints) {
  SmallMap m(3, 60, [](int) { return std::vector<int>{0, 1, 2}; });
  EXPECT_FALSE(is_redundant_keyframe(*m.keyframes[1]));
}

TEST(KeyframeCulling, OnlyObservationsAtTheSameOrAFinerScaleCount) {
  // Keyframe 1 sees the points at level 0, the others at level 3.
  SmallMap m(5, 60, [](int) { return std::vector<int>{0, 1, 2, 3, 4}; }, [](int k) { return k == 1 ? 0 : 3; });
  EXPECT_FALSE(is_redundant_keyframe(*m.keyframes[1]));  // its fine detail is unique
  EXPECT_TRUE(is_redundant_keyframe(*m.keyframes[0]));   // level 3: everyone else is as fine or finer
}

TEST(KeyframeCulling, FewObserverPointsKeepAKeyframe) {
  // Half of keyframe 1's points are seen by only one other keyframe.
  SmallMap m(5, 60, [](int i) { return i < 30 ? std::vector<int>{0, 1, 2, 3, 4} : std::vector<int>{0, 1}; });
  EXPECT_FALSE(is_redundant_keyframe(*m.keyframes[1]));
}

// Tracking asks the same question of a frame before it makes a keyframe: the
// frame is no observer itself, and its outliers do not count.
TEST(KeyframeCulling, AFramesCoverageCountsItsInliersSeenByThreeKeyframes) {
  SmallMap m(4, 60, [](int i) { return i < 50 ? std::vector<int>{0, 1, 2} : std::vector<int>{0}; });
  const KeyFrame& view = *m.keyframes[3];  // stands for the frame: it sees no point itself
  std::vector<std::shared_ptr<MapPoint>> points = m.keyframes[0]->map_points;
  std::vector<bool> outlier(points.size(), false);
  PointCoverage c = point_coverage(*view.features, points, &outlier, nullptr, kCoveringKeyframes);
  EXPECT_EQ(c.considered, 60);
  EXPECT_EQ(c.covered, 50);
  EXPECT_FALSE(c.exceeds(0.9));  // 83%
  for (int i = 50; i < 60; ++i) outlier[i] = true;  // the weak points were outliers
  c = point_coverage(*view.features, points, &outlier, nullptr, kCoveringKeyframes);
  EXPECT_EQ(c.considered, 50);
  EXPECT_TRUE(c.exceeds(0.9));
  // Keyframe 0 asking about itself: two others only.
  EXPECT_EQ(point_coverage(*m.keyframes[0]->features, points, nullptr, m.keyframes[0].get(), kCoveringKeyframes).covered, 0);
  // Tracking counts a point only when one of its observers is older than a
  // bound (an earlier pass): here keyframe 0 is, for a bound of 1, and none for 0.
  EXPECT_EQ(point_coverage(*view.features, points, &outlier, nullptr, kCoveringKeyframes, 1).covered, 50);
  EXPECT_EQ(point_coverage(*view.features, points, &outlier, nullptr, kCoveringKeyframes, 0).covered, 0);
}

// A revisit's own new point, looked for by fusion in older keyframes that view
// it without finding a twin there: the keyframe decision counts those views
// as observers (culling does not).
TEST(KeyframeCulling, AFramesCoverageCanCountOldViewsWithoutATwin) {
  // Points 0..49 are seen by 0, 1, 2; points 50..59 only by 2 and 3, the revisit's.
  SmallMap m(4, 60, [](int i) { return i < 50 ? std::vector<int>{0, 1, 2} : std::vector<int>{2, 3}; });
  const KeyFrame& view = *m.keyframes[3];
  std::vector<std::shared_ptr<MapPoint>> points = m.keyframes[2]->map_points;
  std::vector<bool> outlier(points.size(), false);
  EXPECT_EQ(point_coverage(*view.features, points, &outlier, nullptr, kCoveringKeyframes, 1, true).covered, 50);
  for (int i = 50; i < 60; ++i) points[i]->old_views_without_twin = 1;  // keyframe 0 views them, no twin
  EXPECT_EQ(point_coverage(*view.features, points, &outlier, nullptr, kCoveringKeyframes, 1, true).covered, 60);
  EXPECT_EQ(point_coverage(*view.features, points, &outlier, nullptr, kCoveringKeyframes, 1).covered, 50);
  EXPECT_FALSE(is_redundant_keyframe(*m.keyframes[3]));
}

// Fusion reports the points a keyframe views but holds no twin of (local
// mapping counts them on a revisit's new points as views without a twin).
TEST(KeyframeCulling, FusionReportsThePointsAKeyframeViewsWithoutATwin) {
  SmallMap m(2, 40, [](int) { return std::vector<int>{0, 1}; });
  std::vector<std::shared_ptr<MapPoint>> points;
  for (const auto& w : m.points) {
    points.push_back(w.lock());
    points.back()->descriptor = cv::Mat::zeros(1, 32, CV_8U);
  }
  // Keyframe 2 sees the same place, but none of its features looks like the points.
  Frame unlike = m.fx.make_frame(2, test::row_pose(0), 0.0);
  auto features = std::make_shared<Features>(*unlike.features);
  features->descriptors.setTo(cv::Scalar(255));
  unlike.features = features;
  auto elsewhere = std::make_shared<KeyFrame>(2, 0, unlike);
  m.map.add_keyframe(elsewhere);
  std::vector<MapPoint*> unmatched;
  EXPECT_EQ(fuse(m.map, *elsewhere, points, 3.0, &unmatched), 0);
  EXPECT_EQ(unmatched.size(), points.size());
  // Keyframe 3 holds a twin of each: none is reported.
  auto twins = std::make_shared<KeyFrame>(3, 0, m.fx.make_frame(3, test::row_pose(0), 0.0));
  m.map.add_keyframe(twins);
  unmatched.clear();
  EXPECT_EQ(fuse(m.map, *twins, points, 3.0, &unmatched), 40);
  EXPECT_TRUE(unmatched.empty());
}

// The decision on top of the count: covered beyond the ratio, and still
// tracking half of the reference keyframe's points.
TEST(KeyframeCulling, ACoveredViewNeedsNoKeyframeWhileItTracksHalfTheReference) {
  PointCoverage c;
  c.considered = 100;
  c.covered = 95;
  EXPECT_TRUE(covered_view_needs_no_keyframe(c, 300, 400, 0.9));
  EXPECT_TRUE(covered_view_needs_no_keyframe(c, 200, 400, 0.9));
  EXPECT_FALSE(covered_view_needs_no_keyframe(c, 199, 400, 0.9));  // losing the view: a keyframe it is
  EXPECT_FALSE(covered_view_needs_no_keyframe(c, 300, 400, 0.0));  // the rule off
  c.covered = 90;
  EXPECT_FALSE(covered_view_needs_no_keyframe(c, 300, 400, 0.9));  // not more than 90%
}

// Tracking waits for local mapping (recorded data) through wait_until_idle():
// it must return only once every queued keyframe is done, and never hang once
// the thread has stopped or when there is no thread.
TEST(LocalMappingQueue, WaitUntilIdleReturnsWhenEveryQueuedKeyframeIsDone) {
  SmallMap m(4, 60, [](int) { return std::vector<int>{0, 1, 2, 3}; });
  const std::shared_ptr<Map> map(std::shared_ptr<Map>{}, &m.map);  // not owned: SmallMap keeps it
  Config config;
  config.threaded = true;
  config.before_keyframe_job = [] { std::this_thread::sleep_for(std::chrono::milliseconds(50)); };
  Atlas atlas;
  StepTimes times;
  LocalMapping mapping(config, atlas, times);
  mapping.start_thread();
  mapping.insert(map, {m.keyframes[2], m.keyframes[3]});
  EXPECT_FALSE(mapping.idle());
  mapping.wait_until_idle();
  EXPECT_TRUE(mapping.idle());
  EXPECT_EQ(mapping.keyframes_processed(), 2);
  mapping.stop();
  mapping.wait_until_idle();  // returns: no thread to wait for

  config.threaded = false;
  LocalMapping synchronous(config, atlas, times);
  synchronous.insert(map, {m.keyframes[3]});
  synchronous.wait_until_idle();  // returns at once: the synchronous mode processes in process_pending()
  EXPECT_EQ(synchronous.keyframes_processed(), 0);
  synchronous.process_pending();
  EXPECT_EQ(synchronous.keyframes_processed(), 1);
}

// Tracking interrupts the local BA when it wants a keyframe (live-camera
// rules). An interrupt that comes while a job runs, before its BA, must reach
// that BA; it used to be cleared just before the BA started.
TEST(LocalMappingQueue, AnInterruptDuringAJobCutsItsBundleAdjustmentShort) {
  SmallMap m(4, 60, [](int) { return std::vector<int>{0, 1, 2, 3}; });
  const std::shared_ptr<Map> map(std::shared_ptr<Map>{}, &m.map);  // not owned: SmallMap keeps it
  LocalMapping* running = nullptr;
  Config config;
  config.threaded = true;
  config.before_keyframe_job = [&running] { running->interrupt_ba(); };  // the job has been taken
  Atlas atlas;
  StepTimes times;
  LocalMapping mapping(config, atlas, times);
  running = &mapping;
  mapping.start_thread();
  mapping.insert(map, {m.keyframes[3]});
  mapping.wait_until_idle();
  EXPECT_EQ(mapping.keyframes_processed(), 1);
  EXPECT_EQ(mapping.local_ba_aborted(), 1);
  mapping.stop();
}

}  // namespace
}  // namespace aie::slam
