// Tuning knobs of the SLAM core. Defaults follow ORB-SLAM3's monocular settings.
#pragma once

#include <cstdint>

namespace aie::slam {

struct Config {
  // ORB extraction
  int features = 1000;
  int levels = 8;
  double scale_factor = 1.2;
  int ini_fast = 20;  // FAST threshold tried first in every cell
  int min_fast = 7;   // fallback threshold for cells where ini_fast finds nothing
  // Initialisation
  int init_feature_factor = 3;     // frames before initialisation get this many times the features
  int init_min_features = 100;     // a frame needs this many keypoints to start
  int init_min_matches = 100;      // matches between the two frames
  int init_ransac_iterations = 200;
  double init_min_parallax_deg = 1.0;
  int init_min_triangulated = 50;
  double init_max_window_s = 1.0;  // the first frame is replaced after this much time
  // Tracking
  int min_tracked_inliers = 30;  // local-map tracking below this counts as a failure
  int max_frames_between_keyframes = 0;  // 0: use the camera fps
  // A keyframe is wanted when the frame tracks fewer than this share of the
  // reference keyframe's points (seen by 3 keyframes or more). ORB-SLAM uses
  // 0.9; 0.95 gives ~25% more keyframes and lower drift on the pool sequences
  // (slam/README.md, "Measured").
  double keyframe_tracked_ratio = 0.95;
  // Synchronous mode has no busy local mapping to pace keyframes; it counts as
  // busy for this many frames after each keyframe instead.
  int synchronous_busy_frames = 2;
  // While local mapping is busy a keyframe is queued only when fewer than this
  // many are waiting (0: never, ORB-SLAM's monocular rule; tracking then just
  // cuts the running local BA short and inserts on a later frame).
  int busy_keyframe_queue = 0;
  // Local mapping
  bool threaded = true;       // local mapping in its own thread
  bool deterministic = false; // forces synchronous local mapping and a fixed seed
  uint64_t seed = 0;
  int local_ba_iterations = 10;  // second pass, after 5 robust iterations (as ORB-SLAM)
  int local_ba_window = 20;      // covisible keyframes optimised with the new one
};

}  // namespace aie::slam
