// Tracking's records and the figures derived from them, alone: a start
// that waits, initialises, poses the frames before, tracks and loses the
// track, as Tracking reports it frame by frame.
#include <gtest/gtest.h>

#include <thread>

#include "aie/slam/data/map.hpp"
#include "aie/slam/module/trajectory_recorder.hpp"
#include "map_fixture.hpp"

namespace aie::slam {
namespace {

using test::MapFixture;

struct RecorderScene {
  MapFixture fx;
  std::shared_ptr<Map> map = std::make_shared<Map>(0);
  std::shared_ptr<KeyFrame> first, second;
  RecorderScene() {
    fx.make_points(50);
    first = std::make_shared<KeyFrame>(0, 0, fx.make_frame(2, test::row_pose(2), 0.0));
    second = std::make_shared<KeyFrame>(1, 0, fx.make_frame(4, test::row_pose(4), 0.0));
    map->add_keyframe(first);
    map->add_keyframe(second);
  }
};

TEST(TrajectoryRecorder, FramesPosedAfterTheStartMoveFromUntrackedToTracked) {
  RecorderScene scene;
  TrajectoryRecorder recorder;
  using S = TrackingState;
  // Frames 0..3 (t = 1.0 .. 1.3) wait; frame 2 is the initialiser's reference.
  for (int id = 0; id < 4; ++id) {
    EXPECT_EQ(recorder.add_untracked(1.0 + 0.1 * id), static_cast<size_t>(id));
    recorder.count_frame(1.0 + 0.1 * id, S::NotInitialized, S::NotInitialized, 1);
  }
  recorder.count_init_failure(InitFailure::LowParallax);
  recorder.count_init_failure(InitFailure::LowParallax);
  recorder.count_all_level_attempt();
  // Frame 4 starts the map: it is the second keyframe, the reference the
  // first, and frames 1 and 3 are posed after the start.
  recorder.count_initialisation(1.4, 1.5);
  recorder.set_tracked(2, scene.map, scene.first, Eigen::Isometry3d::Identity(), false);
  recorder.set_tracked(1, scene.map, scene.first, test::row_pose(1) * scene.first->T_cw.inverse(), true);
  recorder.set_tracked(3, scene.map, scene.first, test::row_pose(3) * scene.first->T_cw.inverse(), true);
  EXPECT_EQ(recorder.add_tracked(1.4, scene.map, scene.second, Eigen::Isometry3d::Identity()), 4u);
  recorder.count_frame(1.4, S::NotInitialized, S::Ok, 1);
  // Frames 5 and 6 are tracked, frame 7 loses the track and starts map 2.
  recorder.add_tracked(1.5, scene.map, scene.second, test::row_pose(5) * scene.second->T_cw.inverse());
  recorder.count_frame(1.5, S::Ok, S::Ok, 1);
  recorder.add_tracked(1.6, scene.map, scene.second, test::row_pose(6) * scene.second->T_cw.inverse());
  recorder.count_frame(1.6, S::Ok, S::Ok, 1);
  recorder.add_untracked(1.7);
  recorder.count_frame(1.7, S::Ok, S::Lost, 2);
  // A later initialisation does not move the first one's figures.
  recorder.count_initialisation(2.5, 4.0);

  const Stats st = recorder.stats();
  EXPECT_EQ(st.frames, 8);
  EXPECT_EQ(st.frames_tracked, 6);  // 1..6
  EXPECT_EQ(st.frames_posed_after_init, 2);
  EXPECT_EQ(st.frames_not_initialized, 1);  // frame 0
  EXPECT_EQ(st.frames_lost, 1);
  EXPECT_EQ(st.maps, 2);
  EXPECT_DOUBLE_EQ(st.init_time_s, 0.4);
  EXPECT_EQ(st.init_min_parallax_deg, 1.5);
  EXPECT_NEAR(st.tracking_duration_s, 0.2, 1e-12);  // 1.4 -> 1.6: the start's frame was not yet tracking
  EXPECT_EQ(st.init_failures.at("low_parallax"), 2);
  EXPECT_EQ(st.init_all_level_attempts, 1);

  const auto records = recorder.records();
  ASSERT_EQ(records.size(), 8u);
  const std::vector<bool> tracked = {false, true, true, true, true, true, true, false};
  for (size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(records[i].tracked, tracked[i]) << "record " << i;
    EXPECT_DOUBLE_EQ(records[i].timestamp, 1.0 + 0.1 * i);
    EXPECT_EQ(records[i].map != nullptr, tracked[i]);
  }
  // Each tracked record follows its reference keyframe to the frame's pose.
  for (size_t i : {1, 3, 5, 6}) {
    const Eigen::Isometry3d T_cw = records[i].T_c_ref * records[i].reference->pose_cw();
    EXPECT_LT(test::translation_error(T_cw, test::row_pose(static_cast<int>(i))), 1e-12) << "record " << i;
  }
  EXPECT_EQ(records[2].reference, scene.first);
  EXPECT_THROW(recorder.set_tracked(2, scene.map, scene.first, Eigen::Isometry3d::Identity(), false), std::logic_error);
}

// System reads the records and figures from its caller's thread while tracking writes.
TEST(TrajectoryRecorder, ReadsWhileTrackingWritesSeeWholeRecords) {
  RecorderScene scene;
  TrajectoryRecorder recorder;
  constexpr int kFrames = 2000;
  std::thread tracking([&] {
    for (int i = 0; i < kFrames; ++i) {
      recorder.add_tracked(0.05 * i, scene.map, scene.first, Eigen::Isometry3d::Identity());
      recorder.count_frame(0.05 * i, TrackingState::Ok, TrackingState::Ok, 1);
    }
  });
  size_t seen = 0;
  while (seen < static_cast<size_t>(kFrames)) {
    const auto records = recorder.records();
    for (const auto& r : records) ASSERT_TRUE(r.tracked && r.map && r.reference);
    seen = records.size();
    EXPECT_LE(recorder.stats().frames, kFrames);
  }
  tracking.join();
  EXPECT_EQ(recorder.stats().frames_tracked, kFrames);
}

}  // namespace
}  // namespace aie::slam
