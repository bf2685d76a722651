// Tuning knobs of the SLAM core. Defaults follow ORB-SLAM3's monocular settings
// except where a design note (docs/design/) says why not.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace aie::slam {

struct Config {
  // ORB extraction
  int features = 1000;
  int levels = 8;
  double scale_factor = 1.2;
  int ini_fast = 20;  // FAST threshold tried first in every cell
  int min_fast = 7;   // fallback threshold for cells where ini_fast finds nothing
  // Initialisation
  int init_feature_factor = 5;     // frames before initialisation get this many times the features (ORB-SLAM3's)
  int init_min_features = 100;     // a frame needs this many keypoints to start
  int init_min_matches = 100;      // matches between the two frames
  // Below init_min_matches on level 0 (ORB-SLAM's rule), match every pyramid
  // level: in dark or turbid water the coarser levels' corners repeat better.
  bool init_all_levels_fallback = true;
  int init_ransac_iterations = 200;
  double init_min_parallax_deg = 1.0;
  // The same for a pair in which either frame was enhanced (FrameInfo), as
  // enhancement amplifies the noise that makes wrong first maps
  // (docs/design/0011-initialiser-in-hard-water.md). 0: init_min_parallax_deg.
  double init_min_parallax_deg_enhanced = 0;
  int init_min_triangulated = 50;
  double init_max_window_s = 1.0;  // the first frame is replaced after this much time
  // Once the map exists, pose the frames the initialiser waited through (up
  // to 2 s back) without adding anything to the map, so that no frame is lost
  // (docs/design/0010-pose-frames-before-init.md). false: ORB-SLAM's rule,
  // whose trajectory starts at the pair that initialised.
  bool pose_frames_before_init = true;
  // Tracking
  int min_tracked_inliers = 30;  // local-map tracking below this counts as a failure
  int max_frames_between_keyframes = 0;  // 0: use the camera fps
  // A keyframe is wanted when the frame tracks fewer than this share of the
  // reference keyframe's points (seen by 3 keyframes or more). ORB-SLAM uses
  // 0.9; denser keyframes drift less (docs/experiments/2026-12-slam-core-part-1.md).
  double keyframe_tracked_ratio = 0.95;
  // Local mapping counts as busy for this many frames after each keyframe:
  // keyframes are at least this many frames + 1 apart in the synchronous mode
  // and on recorded data (wait_for_local_mapping), whatever the machine's speed.
  int busy_frames_after_keyframe = 2;
  // No keyframe while more than this share of the frame's tracked points are
  // seen by 3 keyframes or more at the same or a finer scale, one of them
  // older than the local BA window: culling would remove such a keyframe at
  // once (docs/design/0008-covered-views.md). 0: off.
  double keyframe_covered_ratio = 0.9;
  // While local mapping is busy a keyframe is queued only when fewer than this
  // many are waiting (0: never, ORB-SLAM's monocular rule; tracking then just
  // cuts the running local BA short and inserts on a later frame).
  int busy_keyframe_queue = 0;
  // Recorded data: each frame is tracked only once local mapping has finished
  // the keyframes before it, and keyframes are paced by frames as in the
  // synchronous mode, because recorded data outruns local mapping, and a frame
  // tracked on a map still being refined, or keyframes paced by local mapping's
  // speed, cost accuracy that depends on the machine
  // (docs/design/0006-tracking-waits-for-local-mapping.md). false: ORB-SLAM's
  // rules for a live camera that must never stall.
  bool wait_for_local_mapping = true;
  // The covisibility graph never leads back to a place mapped a lap ago, so up
  // to revisit_keyframes keyframes whose camera is within revisit_distance
  // median scene depths of the frame's, looking within revisit_max_angle_deg
  // of its direction, join the local map (docs/design/0007-revisit-search.md).
  // 0: covisibility only, ORB-SLAM's local map.
  int revisit_keyframes = 10;
  double revisit_distance = 1.0;
  double revisit_max_angle_deg = 30;
  // Relocalisation (docs/design/0016-relocalisation.md)
  // A lost frame is relocalised against the keyframes of every map for this
  // long (dataset time, counting only frames with enough features for a
  // query, so that a blackout does not use it up) before a new map is
  // started; until the new map has started, each frame still tries
  // relocalisation before the initialiser. 0: no relocalisation, a new map
  // at once (the behaviour before place recognition).
  double relocalisation_window_s = 1.0;
  // Inliers a relocalised pose needs after the guided search, and the local
  // map during the window after it (ORB-SLAM3's 50).
  int relocalisation_min_inliers = 50;
  // The bag-of-words vocabulary file (slam/place); empty: the shipped
  // orb_k10_L5.aievoc of the build tree or the install, and no relocalisation
  // (with a warning) where neither is found. A file named here must load.
  std::string vocabulary;
  // A map whose scale collapses (its points coming closer, keyframe after
  // keyframe, than the camera's motion explains, by 2x in all) is left for a
  // new map rather than tracked on, and is no relocalisation target after
  // (docs/design/0019-map-collapse.md; Stats::collapses). false: tracked on.
  bool detect_map_collapse = true;
  // Loop closing (docs/design/0018-loop-closing.md): each keyframe local
  // mapping has processed is matched against the older keyframes of its map
  // (the same vocabulary); a loop found is corrected by a Sim(3) and an
  // essential-graph optimisation. false: no loop closing.
  bool loop_closing = true;
  // With loop closing on: after each loop's essential-graph correction, a
  // bundle adjustment over the whole map in a background thread while
  // tracking and local mapping go on; when it ends the map takes its result,
  // keyframes and points added meanwhile moved by their spanning-tree parent's
  // (reference keyframe's) correction; a new loop or merge aborts it
  // (Stats::global_bas). Synchronous in the deterministic mode. Skipped for a
  // map above final_ba_max_keyframes, as the final BA. false: none.
  bool loop_global_ba = true;
  // With loop closing on: each keyframe is also matched against the keyframes
  // of the atlas's other maps (the same checks as a loop's but the drift
  // bound, and the camera's motion continuous across the maps); one
  // recognised there is merged into the active map by a Sim(3), a welding BA
  // and an essential-graph optimisation, so a map split by a tracking loss
  // becomes one again (docs/design/0021-map-merging.md). A merge is refused
  // where another place of either map also verifies (a repetitive seabed).
  bool map_merging = true;
  // Localisation only (ORB-SLAM3's mode, for a loaded atlas: System::adopt_atlas):
  // no keyframe is made, so local mapping has nothing to do, a lost camera
  // relocalises for as long as it takes instead of starting a new map, and
  // the final BA is skipped; the atlas stays as it was loaded.
  bool localisation_only = false;
  // Local mapping
  bool threaded = true;       // local mapping in its own thread
  bool deterministic = false; // forces synchronous local mapping and a fixed seed
  uint64_t seed = 0;
  int local_ba_iterations = 10;  // second pass, after 5 robust iterations (as ORB-SLAM)
  // Covisible keyframes optimised with the new one; a smaller window is
  // cheaper but costs accuracy (docs/experiments/2026-12-slam-core-part-1.md).
  int local_ba_window = 20;
  // In a map started from the coarse levels (Map::coarse_start), a new
  // point's rays must part by ORB-SLAM's 1.15 deg times the coarser
  // keypoint's level scale to this power, because noisy coarse corners from
  // short baselines triangulate too close and shrink the map
  // (docs/design/0011-initialiser-in-hard-water.md). 0: 1.15 deg everywhere.
  double coarse_start_parallax_power = 1.5;
  // Iterations of a bundle adjustment over every keyframe and point of each
  // map when the run ends (shutdown()): the trajectory follows the refined
  // keyframes. 0: the map stays as local mapping left it.
  int final_ba_iterations = 20;
  // Maps with more keyframes than this skip the final BA (reported in
  // Stats::final_ba_skipped_maps), as its time and memory grow with every
  // observation (docs/design/0012-final-ba.md).
  int final_ba_max_keyframes = 500;
  // Called by local mapping before each keyframe it takes; tests use it to
  // stand for a slow or loaded machine.
  std::function<void()> before_keyframe_job;
};

}  // namespace aie::slam
