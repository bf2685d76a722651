// The monocular SLAM system: ORB features, two-view initialisation, tracking
// against the local map and local mapping with bundle adjustment in Ceres.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "aie/camera/pinhole_camera.hpp"
#include "aie/slam/atlas_snapshot.hpp"
#include "aie/slam/config.hpp"
#include "aie/slam/types.hpp"

namespace aie::slam {

struct TrackResult {
  TrackingState state = TrackingState::NotInitialized;
  bool has_pose = false;
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  int features = 0;  // keypoints extracted
  int inliers = 0;   // map points matched and kept by the pose optimisation
  bool new_keyframe = false;
  bool initialized_now = false;  // this frame completed an initialisation
  bool relocalized = false;      // this frame was relocalised after a loss
  int64_t map_id = -1;           // the map the pose is in; -1 without a pose
  // This frame found its map collapsing (Config::detect_map_collapse): the
  // pose is the old map's, and the frames after it start a new map.
  bool map_collapsed = false;
};

// One return from a loss by relocalisation (Config::relocalisation_window_s).
struct Relocalisation {
  double timestamp = 0;     // of the relocalised frame
  int frames_lost = 0;      // frames from the one that lost track to this one, that one included
  double seconds_lost = 0;  // dataset time from the loss
  uint64_t map_id = 0;      // the map it returned to
  bool other_map = false;   // not the map that was lost (an older one)
};

// A map left because it was collapsing (Config::detect_map_collapse).
struct MapCollapse {
  double timestamp = 0;  // of the frame whose keyframe showed it
  std::string reason;    // "scale_shrink" (aie/slam/module/map_health.hpp)
  uint64_t map_id = 0;   // the map left
  double depth_ratio = 0;  // its points' median distance then, over that in its first second
};

// One loop closed (Config::loop_closing).
struct LoopClosure {
  double timestamp = 0;        // of the keyframe that closed it
  uint64_t keyframe_id = 0;    // that keyframe
  uint64_t loop_keyframe_id = 0;  // the earlier keyframe it matched
  uint64_t map_id = 0;
  int inliers = 0;       // Sim(3) inliers after the refinement
  int matches = 0;       // matches with the points around the loop keyframe
  double scale = 1;      // the correction's scale (the drift in scale it removed)
  int points_fused = 0;  // duplicated points merged
};

// One global bundle adjustment after a loop (Config::loop_global_ba).
struct GlobalBundleAdjustment {
  double timestamp = 0;     // of the keyframe whose loop started it
  uint64_t map_id = 0;
  int keyframes = 0;        // in the BA (the map when it started)
  int points = 0;
  bool aborted = false;     // stopped by a new loop or a merge: the map kept the correction only
  double seconds = 0;       // wall time from its start to the map updated (or the abort)
  int keyframes_propagated = 0;  // added while it ran, moved with their spanning-tree parent
  int points_propagated = 0;     // added while it ran, moved with their reference keyframe
  int frames_during = 0;         // frames tracking took while it ran (threaded mode)
};

// One map merged into the active one (Config::map_merging).
struct MapMerge {
  double timestamp = 0;            // of the keyframe that recognised the other map
  uint64_t keyframe_id = 0;        // that keyframe (of the active map)
  uint64_t merge_keyframe_id = 0;  // the other map's keyframe it matched
  uint64_t map_id = 0;             // the map kept: the active one
  uint64_t merged_map_id = 0;      // the map moved into it (gone since)
  int inliers = 0;                 // Sim(3) inliers after the refinement
  int matches = 0;                 // matches with the points around the matched keyframe
  double scale = 1;                // of the similarity from the merged map's frame into the kept one's
  int keyframes_moved = 0;         // the merged map's keyframes
  int points_fused = 0;            // duplicated points merged at the seam
};

struct Stats {
  int frames = 0;
  int frames_tracked = 0;  // frames with state Ok
  int frames_lost = 0;
  int frames_not_initialized = 0;
  int frames_posed_after_init = 0;  // of frames_tracked: posed once the map existed (Config::pose_frames_before_init)
  int keyframes = 0;   // alive keyframes over all maps
  int map_points = 0;  // alive map points over all maps
  int maps = 0;        // maps created (a new one after every loss; a merge does not lower it)
  int keyframes_culled = 0;
  int map_points_culled = 0;
  int local_ba_aborted = 0;  // local BAs cut short for a waiting keyframe (threaded mode)
  int final_ba_skipped_maps = 0;  // maps over Config::final_ba_max_keyframes at shutdown
  double mapping_wait_s = 0;  // wall time tracking waited for a busy local mapping (Config::wait_for_local_mapping)
  double init_time_s = -1;  // dataset time from the first frame to the first initialisation; -1: never
  double init_min_parallax_deg = -1;  // the least parallax the first start needed (FrameInfo::enhanced); -1: never
  double tracking_duration_s = 0;  // dataset time spent in state Ok
  std::map<std::string, int> init_failures;  // by reason (to_string(InitFailure))
  int init_all_level_attempts = 0;  // two-view attempts matched over every level (Config::init_all_levels_fallback)
  std::map<std::string, std::pair<double, int>> step_times_ms;  // step -> (total wall ms, calls)
  std::vector<Relocalisation> relocalisations;  // every return from a loss, in order
  int relocalisation_attempts = 0;  // frames that queried the keyframe database
  int keyframes_indexed = 0;        // keyframes in the keyframe database (every map)
  std::vector<LoopClosure> loops;   // every loop closed, in order
  std::vector<MapMerge> merges;     // every map merged, in order (maps - merges: the maps left)
  int merges_refused = 0;           // merges whose geometry held but whose motion across the maps did not
  std::vector<MapCollapse> collapses;  // every map left as collapsing, in order
  double loop_closing_s = 0;        // wall time in the loop-closing module (detection and correction, merges too)
  int loops_refused = 0;            // loops whose geometry held but whose correction drift could not explain
  std::vector<GlobalBundleAdjustment> global_bas;  // every global BA after a loop, in order (aborted ones too)
  int keyframes_loaded = 0;         // by adopt_atlas() (a map file)
};

// What the caller knows of a frame that the pixels do not say.
struct FrameInfo {
  // The image was enhanced before tracking (contrast-limited equalisation,
  // dehazing): its noise is amplified, so a two-view start from it needs
  // Config::init_min_parallax_deg_enhanced.
  bool enhanced = false;
};

// track() and shutdown() come from one thread, the caller's (tracking runs on
// it). trajectory(), keyframe_trajectory(), map_points() and stats() may come
// from any thread, also while track() runs: they take the locks of what they
// read.
class System {
 public:
  // Throws std::invalid_argument for a camera or configuration that cannot work.
  System(const aie::camera::PinholeCamera& camera, const Config& config);
  ~System();  // stops local mapping and joins its thread
  System(const System&) = delete;
  System& operator=(const System&) = delete;

  // image: 8-bit gray or BGR (BGR is converted). Timestamps must increase.
  TrackResult track(const cv::Mat& image, double timestamp, const FrameInfo& info = {});
  // Finishes the queued keyframes and joins the local-mapping thread. Idempotent.
  void shutdown();

  // Every tracked frame, camera-to-world, expressed through its reference keyframe
  // so that it follows the final map (ORB-SLAM style).
  std::vector<StampedPose> trajectory() const;
  std::vector<StampedPose> keyframe_trajectory() const;
  std::vector<Eigen::Vector3d> map_points() const;
  Stats stats() const;

  // The live keyframes and points of every map, with the camera, the
  // feature settings and the vocabulary's identity (slam/io writes it to a
  // map file). Best after shutdown(), when local mapping is done with them.
  AtlasSnapshot export_atlas() const;
  // Starts this system in a saved atlas, before its first frame: the maps
  // replace the empty one, their keyframes are indexed for relocalisation
  // (words recomputed), and tracking starts lost, relocalising each frame
  // against them (Config::relocalisation_window_s, then a new map as after
  // any loss; never with Config::localisation_only). Throws AtlasMismatch for
  // a snapshot of another camera, pyramid or vocabulary, or one that
  // validate() refuses; std::logic_error after the first frame.
  void adopt_atlas(const AtlasSnapshot& atlas);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aie::slam
