// The keyframe decision alone: figures in, a decision out, without a map or
// a local-mapping thread.
#include <gtest/gtest.h>

#include "aie/slam/module/keyframe_policy.hpp"
#include "aie/slam/module/local_mapping.hpp"

namespace aie::slam {
namespace {

using Action = KeyframeDecision::Action;

// A frame that tracks 300 of the reference keyframe's 400 points: under the
// 0.95 share, so a keyframe is wanted.
KeyframeFigures losing_view(uint64_t frame_id, uint64_t last_keyframe_frame_id) {
  KeyframeFigures f;
  f.frame_id = frame_id;
  f.inliers = 300;
  f.reference_matches = 400;
  f.last_keyframe_frame_id = last_keyframe_frame_id;
  f.last_keyframe_id = 5;  // within the local BA window: the covered-view rule cannot apply
  return f;
}

PointCoverage uncovered(uint64_t) { return {}; }

Config synchronous() {
  Config c;
  c.threaded = false;
  return c;
}

TEST(KeyframePolicy, TheLongestGapFollowsTheFrameRateUnlessSet) {
  EXPECT_EQ(KeyframePolicy(Config{}, 20).max_frames_between_keyframes(), 20);
  EXPECT_EQ(KeyframePolicy(Config{}, 0).max_frames_between_keyframes(), 30);  // unknown rate
  Config c;
  c.max_frames_between_keyframes = 7;
  EXPECT_EQ(KeyframePolicy(c, 20).max_frames_between_keyframes(), 7);
}

TEST(KeyframePolicy, AFrameThatTracksTheReferenceWellNeedsNoKeyframe) {
  const KeyframePolicy policy(synchronous(), 20);
  KeyframeFigures f = losing_view(100, 50);  // long overdue
  f.inliers = 390;                          // 97.5% of the reference's points
  EXPECT_EQ(policy.decide(f, uncovered).action, Action::None);
  f.inliers = 15;  // too few to be a keyframe at all
  EXPECT_EQ(policy.decide(f, uncovered).action, Action::None);
  f.inliers = 300;
  EXPECT_EQ(policy.decide(f, uncovered).action, Action::Insert);
}

// Synchronous local mapping is "busy" for busy_frames_after_keyframe frames.
TEST(KeyframePolicy, SynchronouslyAKeyframeComesOnceTheBusyFramesHavePassed) {
  const KeyframePolicy policy(synchronous(), 20);
  EXPECT_EQ(policy.decide(losing_view(11, 10), uncovered).action, Action::None);
  EXPECT_EQ(policy.decide(losing_view(12, 10), uncovered).action, Action::None);
  EXPECT_EQ(policy.decide(losing_view(13, 10), uncovered).action, Action::Insert);
}

// A live camera: an idle local mapping takes the keyframe at once.
TEST(KeyframePolicy, ALiveCamerasIdleLocalMappingTakesTheKeyframeAtOnce) {
  Config c;
  c.wait_for_local_mapping = false;
  const KeyframePolicy policy(c, 20);
  KeyframeFigures f = losing_view(11, 10);
  f.mapping_idle = true;
  EXPECT_EQ(policy.decide(f, uncovered).action, Action::Insert);
  f.frame_id = 10;  // the keyframe's own frame
  EXPECT_EQ(policy.decide(f, uncovered).action, Action::None);
}

// Recorded data (wait_for_local_mapping, threaded): tracking has waited for
// local mapping before the frame, so keyframes are paced by frames as in the
// synchronous mode, whether local mapping reads idle or not: paced by an idle
// local mapping, a fast machine made a keyframe of nearly every frame
// (docs/design/0006-tracking-waits-for-local-mapping.md).
TEST(KeyframePolicy, OnRecordedDataKeyframesArePacedByFramesNotByLocalMappingsSpeed) {
  const KeyframePolicy policy(Config{}, 20);
  for (const bool idle : {true, false}) {
    KeyframeFigures f = losing_view(11, 10);
    f.mapping_idle = idle;
    EXPECT_EQ(policy.decide(f, uncovered).action, Action::None) << "idle " << idle;
    f.frame_id = 12;
    EXPECT_EQ(policy.decide(f, uncovered).action, Action::None) << "idle " << idle;
    f.frame_id = 13;
    const KeyframeDecision d = policy.decide(f, uncovered);
    EXPECT_EQ(d.action, Action::Insert) << "idle " << idle;
    EXPECT_FALSE(d.interrupt_local_ba);
  }
}

// A live camera (ORB-SLAM's monocular rule): nothing until a keyframe is
// overdue, then the local BA is cut short; the keyframe is queued only while
// the queue is shorter than busy_keyframe_queue.
TEST(KeyframePolicy, ALiveCameraCutsTheLocalBaShortOnceAKeyframeIsOverdue) {
  Config c;
  c.wait_for_local_mapping = false;
  const KeyframePolicy policy(c, 20);
  KeyframeDecision d = policy.decide(losing_view(29, 10), uncovered);
  EXPECT_EQ(d.action, Action::None);
  EXPECT_FALSE(d.interrupt_local_ba);
  d = policy.decide(losing_view(30, 10), uncovered);
  EXPECT_EQ(d.action, Action::None);  // busy_keyframe_queue 0: never queued
  EXPECT_TRUE(d.interrupt_local_ba);
  c.busy_keyframe_queue = 2;
  const KeyframePolicy queueing(c, 20);
  KeyframeFigures f = losing_view(30, 10);
  f.mapping_queued = 1;
  d = queueing.decide(f, uncovered);
  EXPECT_EQ(d.action, Action::Insert);
  EXPECT_TRUE(d.interrupt_local_ba);
  f.mapping_queued = 2;
  EXPECT_EQ(queueing.decide(f, uncovered).action, Action::None);
}

// The covered-view rule asks for the frame's coverage only when it can
// apply, counting points seen by a keyframe older than the local BA window.
TEST(KeyframePolicy, ACoveredViewNeedsNoKeyframeUnlessOneIsOverdue) {
  const KeyframePolicy policy(synchronous(), 20);
  KeyframeFigures f = losing_view(20, 10);
  f.last_keyframe_id = 50;
  int calls = 0;
  uint64_t bound = 0;
  const auto covered = [&](uint64_t one_observer_before) {
    ++calls;
    bound = one_observer_before;
    PointCoverage c;
    c.considered = 100;
    c.covered = 95;
    return c;
  };
  EXPECT_EQ(policy.decide(f, covered).action, Action::None);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(bound, 50u - Config{}.local_ba_window);
  EXPECT_EQ(policy.decide(f, uncovered).action, Action::Insert);
  f.frame_id = 30;  // 20 frames since the last keyframe: overdue, coverage or not
  EXPECT_EQ(policy.decide(f, covered).action, Action::Insert);
  EXPECT_EQ(calls, 1);
  f.frame_id = 20;
  f.last_keyframe_id = Config{}.local_ba_window;  // no keyframe older than the window yet
  EXPECT_EQ(policy.decide(f, covered).action, Action::Insert);
  EXPECT_EQ(calls, 1);
}

TEST(KeyframePolicy, AYoungMapsReferencePointsNeedTwoObservers) {
  EXPECT_EQ(KeyframePolicy::reference_min_observations(2), 2);
  EXPECT_EQ(KeyframePolicy::reference_min_observations(3), 3);
}

}  // namespace
}  // namespace aie::slam
