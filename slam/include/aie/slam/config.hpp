// Tuning knobs of the SLAM core. Defaults follow ORB-SLAM3's monocular settings.
#pragma once

#include <cstdint>
#include <functional>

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
  // The same for a pair in which either frame was enhanced (FrameInfo): a
  // contrast stretch or dehazing amplifies the sensor noise, and its extra,
  // weaker corners gave wrong first maps at 1.0 deg in hard water
  // (slam/README.md, "ORB-SLAM3's 5x features before the start"). 0: init_min_parallax_deg.
  double init_min_parallax_deg_enhanced = 0;
  int init_min_triangulated = 50;
  double init_max_window_s = 1.0;  // the first frame is replaced after this much time
  // Once the map exists, the frames the initialiser waited through are
  // posed against it: those matched to its first frame through the matches
  // (from the pose interpolated between the two keyframes), the earlier ones
  // (first frames replaced, up to 2 s back) by tracking backwards from the
  // first keyframe. Nothing is added to the map. false: ORB-SLAM's, whose
  // trajectory starts at the pair that initialised (slam/README.md, "The
  // frames before the start").
  bool pose_frames_before_init = true;
  // Tracking
  int min_tracked_inliers = 30;  // local-map tracking below this counts as a failure
  int max_frames_between_keyframes = 0;  // 0: use the camera fps
  // A keyframe is wanted when the frame tracks fewer than this share of the
  // reference keyframe's points (seen by 3 keyframes or more). ORB-SLAM uses
  // 0.9; 0.95 gives ~25% more keyframes and lower drift on the pool sequences
  // (slam/README.md, "Measured").
  double keyframe_tracked_ratio = 0.95;
  // Local mapping counts as busy for this many frames after each keyframe: the
  // synchronous mode (nothing busy to pace keyframes) then counts it idle; the
  // threaded mode with wait_for_local_mapping waits for it from then on.
  int busy_frames_after_keyframe = 2;
  // No keyframe while more than this share of the frame's tracked points are
  // seen by 3 keyframes or more at the same or a finer scale, one of them
  // older than the local BA window (a revisit): culling's redundancy rule,
  // applied before the keyframe costs a local mapping job (slam/README.md,
  // "Covered views"). 0: off.
  double keyframe_covered_ratio = 0.9;
  // While local mapping is busy a keyframe is queued only when fewer than this
  // many are waiting (0: never, ORB-SLAM's monocular rule; tracking then just
  // cuts the running local BA short and inserts on a later frame).
  int busy_keyframe_queue = 0;
  // Recorded data comes faster than a camera, so tracking can outrun local
  // mapping: it then inserts keyframes late and cuts every local BA short, and
  // the map's scale drifts (the rendered room lost 4x in 6 s) or tracking is
  // lost. With this set, a keyframe wanted while local mapping is busy
  // busy_frames_after_keyframe frames after the last one waits for it to finish,
  // BA included: the threaded mode paces keyframes as the synchronous one does,
  // whatever the machine's speed. false: ORB-SLAM's rules for a live camera that
  // must never stall (skip while busy; cut the BA short once one is overdue).
  bool wait_for_local_mapping = true;
  // Revisits: the covisibility graph never leads back to a place mapped a lap
  // ago, so up to revisit_keyframes keyframes whose camera is within
  // revisit_distance median scene depths of the frame's, looking within
  // revisit_max_angle_deg of its direction, join the local map (slam/README.md,
  // "Revisits"). 0: covisibility only, ORB-SLAM's local map.
  int revisit_keyframes = 10;
  double revisit_distance = 1.0;
  double revisit_max_angle_deg = 30;
  // Local mapping
  bool threaded = true;       // local mapping in its own thread
  bool deterministic = false; // forces synchronous local mapping and a fixed seed
  uint64_t seed = 0;
  int local_ba_iterations = 10;  // second pass, after 5 robust iterations (as ORB-SLAM)
  // Covisible keyframes optimised with the new one. 10 makes the local BA ~35%
  // cheaper now that revisits let keyframes see earlier passes' points, but
  // cost accuracy (demo loop 2.6 -> 9.0 mm; slam/README.md, "Measured").
  int local_ba_window = 20;
  // In a map started from the coarse levels (Map::coarse_start), a new
  // point's rays must part by ORB-SLAM's 1.15 deg times the coarser
  // keypoint's level scale to this power: a coarse point's placement error
  // there is large, and the per-point parallax test otherwise keeps the ones
  // whose noise made them look closer, so the map shrank (slam/README.md,
  // "Coarse levels"). 0: 1.15 deg at every level, as ORB-SLAM.
  double coarse_start_parallax_power = 1.5;
  // Iterations of a bundle adjustment over every keyframe and point of each
  // map when the run ends (shutdown()): the trajectory follows the refined
  // keyframes. 0: the map stays as local mapping left it.
  int final_ba_iterations = 20;
  // Maps with more keyframes than this skip the final BA (reported in
  // Stats::final_ba_skipped_maps): its Ceres problem grows with every
  // observation (1,557 keyframes, 127k points: 17 s and ~1 GB peak RSS).
  int final_ba_max_keyframes = 500;
  // Called by local mapping before each keyframe it takes; tests use it to
  // stand for a slow or loaded machine.
  std::function<void()> before_keyframe_job;
};

}  // namespace aie::slam
