// Tracking, the per-frame state machine: initialisation, then per frame a pose
// from the constant-velocity model (or the reference keyframe), refined against
// the local map. KeyframePolicy decides on keyframes, PreInitPoser poses the
// frames that came before the map, TrajectoryRecorder keeps every frame's
// record. After a loss the Relocalizer tries every frame against the keyframes
// of every map for Config::relocalisation_window_s, then a new map is started
// (and relocalisation is still tried before each initialisation attempt).
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "aie/slam/config.hpp"
#include "aie/slam/data/map.hpp"
#include "aie/slam/module/initializer.hpp"
#include "aie/slam/module/keyframe_policy.hpp"
#include "aie/slam/module/map_health.hpp"
#include "aie/slam/module/pre_init_poser.hpp"
#include "aie/slam/module/trajectory_recorder.hpp"
#include "aie/slam/system.hpp"
#include "aie/slam/timing.hpp"

namespace aie::slam {

// The step (in Stats::step_times_ms) that times tracking waiting for a busy
// local mapping; System::stats() sums it into Stats::mapping_wait_s.
inline constexpr const char* kWaitForMappingStep = "track_wait_for_mapping";

class LocalMapping;
class Relocalizer;

class Tracking {
 public:
  // relocalizer: null for no relocalisation (a new map at once after a loss).
  Tracking(const Config& config, Atlas& atlas, LocalMapping& local_mapping, double fps, StepTimes& times,
           const Relocalizer* relocalizer = nullptr);
  // Takes the frame's features; fills result. Locks the active map as needed.
  TrackResult track(Frame frame) AIE_EXCLUDES(map_data);
  bool initialized() const { return state_ == TrackingState::Ok; }
  // The initialiser's frames get more features (Config::init_feature_factor);
  // a lost frame, which relocalisation matches to keyframes, does not.
  bool wants_init_features() const { return state_ == TrackingState::NotInitialized; }
  // The atlas was just loaded (System::adopt_atlas): the first frames are
  // lost ones, relocalised against it for Config::relocalisation_window_s
  // before a new map may start (never with Config::localisation_only).
  void start_lost_in_loaded_atlas();

  using FrameRecord = TrajectoryRecorder::FrameRecord;
  // Copies (the records point into the maps; callers lock those).
  std::vector<FrameRecord> records() const { return recorder_.records(); }
  Stats stats() const { return recorder_.stats(); }  // tracking-side counters only
  // Map `from` was merged into `into` (loop closing's thread, both maps'
  // mutexes held): the frames recorded in `from` are `into`'s now, their
  // poses relative to their keyframes rescaled by `scale`.
  void map_merged(const std::shared_ptr<Map>& from, const std::shared_ptr<Map>& into, double scale)
      AIE_REQUIRES(map_data);

 private:
  TrackResult initialize(Frame& frame) AIE_EXCLUDES(map_data);
  bool create_initial_map(Frame& frame, const MonocularInitializer::Attempt& attempt) AIE_EXCLUDES(map_data);
  bool track_with_motion_model(Frame& frame) AIE_REQUIRES(map_data);
  bool track_reference_keyframe(Frame& frame) AIE_REQUIRES(map_data);
  bool track_local_map(Frame& frame, int& inliers) AIE_REQUIRES(map_data);
  void update_local_map(Frame& frame) AIE_REQUIRES(map_data);
  void add_revisited_keyframes(const Frame& frame) AIE_REQUIRES(map_data);
  KeyframeDecision decide_keyframe(const Frame& frame, int inliers) const AIE_REQUIRES(map_data);
  void create_keyframe(Frame& frame) AIE_REQUIRES(map_data);
  // Feeds the new keyframe to its map's health monitor (Config::detect_map_collapse).
  std::optional<CollapseVerdict> watch_map_health(const Map& map, const KeyFrame& keyframe, int tracked)
      AIE_REQUIRES(map_data);
  // The active map was found collapsing on `frame`: recorded, left for a new
  // map, and no longer a relocalisation target (merging may still join it).
  void leave_collapsed_map(const Frame& frame, const CollapseVerdict& verdict);
  void start_new_map();
  // Tracking failed on `frame`: relocalisation from the next frame, or a new map.
  void lost(const Frame& frame);
  // Tries the database's candidates; on success the frame is tracked in the
  // candidate's map (result filled, record added) and true is returned.
  bool relocalize(Frame& frame, TrackResult& result) AIE_EXCLUDES(map_data);
  bool recently_relocalized(const Frame& frame) const {
    return relocalized_once_ && frame.id < last_relocalized_frame_id_ + keyframe_policy_.max_frames_between_keyframes();
  }
  // The frame's record: tracked (through frame.reference_keyframe) or not. Returns its index.
  size_t add_record(const Frame& frame, bool tracked, const Eigen::Isometry3d& T_c_ref = Eigen::Isometry3d::Identity());
  // Makes `frame` the initialiser's reference; the old one and the frames
  // matched to it wait in poser_ for the backward tracking.
  void replace_reference(const Frame& frame);

  Config config_;
  StepTimes& times_;
  Atlas& atlas_;
  LocalMapping& local_mapping_;
  KeyframePolicy keyframe_policy_;
  PreInitPoser poser_;
  TrajectoryRecorder recorder_;
  TrackingState state_ = TrackingState::NotInitialized;
  MonocularInitializer initializer_;
  size_t reference_record_index_ = 0;  // the initial frame's record, fixed up on success
  Frame last_frame_;
  Eigen::Isometry3d last_ref_pose_at_track_ = Eigen::Isometry3d::Identity();  // reference pose when last_frame_ was tracked
  uint64_t last_keyframe_id_ = 0;
  bool has_velocity_ = false;
  Eigen::Isometry3d velocity_ = Eigen::Isometry3d::Identity();
  std::shared_ptr<KeyFrame> reference_keyframe_;
  uint64_t last_keyframe_frame_id_ = 0;
  std::vector<std::shared_ptr<KeyFrame>> local_keyframes_;
  std::vector<std::shared_ptr<MapPoint>> local_points_;
  uint64_t init_attempts_ = 0;
  const Relocalizer* relocalizer_;
  bool new_map_pending_ = false;  // start_new_map() was called: the next initialisation creates the map
  bool lost_once_ = false;        // a map was lost: its keyframes are candidates from now on
  uint64_t lost_frame_id_ = 0;    // the frame that lost track last
  double lost_timestamp_ = 0;
  double lost_tried_s_ = 0;   // dataset time of the lost frames with enough features for a query
  double last_timestamp_ = 0;  // of the previous frame
  uint64_t lost_map_id_ = 0;
  bool relocalized_once_ = false;
  uint64_t last_relocalized_frame_id_ = 0;
  bool loaded_start_pending_ = false;  // start_lost_in_loaded_atlas(): the first frame starts the loss
  MapHealthParams health_params_;
  std::map<uint64_t, MapHealthMonitor> health_;  // by map id
  std::optional<CollapseVerdict> collapse_;  // found by the keyframe of the frame being tracked
  std::set<uint64_t> collapsed_maps_;
};

}  // namespace aie::slam
