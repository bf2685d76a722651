// Tracking: initialisation, then per frame a pose from the constant-velocity
// model (or the reference keyframe), refined against the local map, and the
// keyframe decision. After a loss a new map is started (relocalisation and map
// merging come with part 2).
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include "aie/slam/config.hpp"
#include "aie/slam/data/map.hpp"
#include "aie/slam/module/initializer.hpp"
#include "aie/slam/system.hpp"
#include "aie/slam/timing.hpp"

namespace aie::slam {

// The step (in Stats::step_times_ms) that times tracking waiting for a busy
// local mapping; System::stats() sums it into Stats::mapping_wait_s.
inline constexpr const char* kWaitForMappingStep = "track_wait_for_mapping";

class LocalMapping;
struct PointCoverage;

// The covered-view rule of the keyframe decision (Config::keyframe_covered_ratio):
// a view whose points are covered beyond `ratio` needs no keyframe, as long
// as it still tracks at least half of the reference keyframe's points (a
// frame losing its view keeps getting keyframes). `ratio` 0: never.
bool covered_view_needs_no_keyframe(const PointCoverage& coverage, int inliers, int reference_matches, double ratio);

class Tracking {
 public:
  Tracking(const Config& config, Atlas& atlas, LocalMapping& local_mapping, double fps, StepTimes& times);
  // Takes the frame's features; fills result. Locks the active map as needed.
  TrackResult track(Frame frame);
  bool initialized() const { return state_ == TrackingState::Ok; }

  struct FrameRecord {
    double timestamp = 0;
    bool tracked = false;
    std::shared_ptr<Map> map;
    std::shared_ptr<KeyFrame> reference;
    Eigen::Isometry3d T_c_ref = Eigen::Isometry3d::Identity();
  };
  // Copies (the records point into the maps; callers lock those).
  std::vector<FrameRecord> records() const;
  Stats stats() const;  // tracking-side counters only

 private:
  TrackResult initialize(Frame& frame);
  bool create_initial_map(Frame& frame, const MonocularInitializer::Attempt& attempt);
  bool track_with_motion_model(Frame& frame);
  bool track_reference_keyframe(Frame& frame);
  bool track_local_map(Frame& frame, int& inliers);
  void update_local_map(Frame& frame);
  void add_revisited_keyframes(const Frame& frame);
  enum class KeyframeDecision { None, Insert, InsertAfterMapping };
  KeyframeDecision decide_keyframe(const Frame& frame, int inliers) const;
  void create_keyframe(Frame& frame);
  void discard_outliers(Frame& frame);
  void start_new_map();
  void add_record(const Frame& frame, bool tracked, const Eigen::Isometry3d& T_c_ref = Eigen::Isometry3d::Identity());
  void count_failure(InitFailure reason);
  // Poses waiting_ against the new map's two keyframes: those matched to the
  // first keyframe through the matches, the earlier ones by tracking
  // backwards from it. Caller holds the map lock.
  void pose_waiting_frames(const Frame& reference, const std::shared_ptr<KeyFrame>& first,
                           const std::shared_ptr<KeyFrame>& second, double second_time);
  // Makes `frame` the initialiser's reference; the old one and the frames
  // matched to it stay in waiting_ for the backward tracking.
  void replace_reference(const Frame& frame);

  Config config_;
  StepTimes& times_;
  Atlas& atlas_;
  LocalMapping& local_mapping_;
  int max_frames_between_keyframes_;
  TrackingState state_ = TrackingState::NotInitialized;
  MonocularInitializer initializer_;
  size_t reference_record_index_ = 0;  // the initial frame's record, fixed up on success
  Frame last_frame_;
  Eigen::Isometry3d last_ref_pose_at_track_ = Eigen::Isometry3d::Identity();  // reference pose when last_frame_ was tracked
  bool last_frame_tracked_ = false;
  uint64_t last_keyframe_id_ = 0;
  bool has_velocity_ = false;
  Eigen::Isometry3d velocity_ = Eigen::Isometry3d::Identity();
  std::shared_ptr<KeyFrame> reference_keyframe_;
  uint64_t last_keyframe_frame_id_ = 0;
  std::vector<std::shared_ptr<KeyFrame>> local_keyframes_;
  std::vector<std::shared_ptr<MapPoint>> local_points_;
  uint64_t init_attempts_ = 0;
  // Frames since the map's start that did not initialise, with their
  // records: posed once the map exists (Config::pose_frames_before_init).
  struct WaitingFrame {
    size_t record = 0;
    Frame frame;
    // Reference keypoint -> this frame's keypoint, -1 none; empty for frames
    // before the reference (earlier references and the frames matched to them).
    std::vector<int> matches12;
  };
  std::vector<WaitingFrame> waiting_;

  mutable std::mutex records_mutex_;
  std::vector<FrameRecord> records_;
  Stats stats_;
  double first_timestamp_ = -1;
  double last_timestamp_ = -1;
};

}  // namespace aie::slam
