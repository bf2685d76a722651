// The map-health monitor: decides, from a map's own statistics and without
// ground truth, that the map being tracked is collapsing (its scale shrinking
// towards zero while the camera goes on "tracking" it), so that tracking can
// start a new map instead of reporting a wrong one as good
// (docs/design/0019-map-collapse.md).
//
// The rule: a static point's distance from the camera changes by at most the
// distance the camera moved. So from one keyframe to the next, the median
// distance of the points in the view both keyframes share may fall by the
// baseline between them, not more. A map whose scale shrinks (new points
// triangulated too close from noisy short baselines, and the camera tracked
// at their scale) shows the scene in that view falling closer, keyframe after
// keyframe, faster than the camera moves. The monitor adds up that
// unexplained shrink in log scale (a CUSUM, reset at zero) and calls the map
// collapsing once it exceeds MapHealthParams::shrink_factor. Units cancel
// (distances over distances), so the rule holds at any map scale and needs no
// ground truth. Only the shared view counts because a camera that turns sees
// other places, nearer or farther, without any point having moved.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aie/slam/data/map_lock.hpp"

namespace aie::slam {

class KeyFrame;
struct CameraGeometry;

// What a keyframe says of its map's health, measured when it is made.
struct KeyframeHealth {
  double timestamp = 0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // the camera centre, map units
  double median_range = 0;  // median distance of the keyframe's points from the camera, map units
  double median_depth = 0;  // the same as camera z (logged, for comparison)
  int points = 0;           // the keyframe's points
  int tracked = 0;          // the frame's inliers
  // What the next keyframe compares with: the view (pose and image) and the
  // points' positions as they were when this keyframe was made.
  Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
  std::shared_ptr<const CameraGeometry> camera;
  std::vector<Eigen::Vector3d> positions;
  uint64_t map_corrections = 0;  // Map::corrections then: which frame the above are in
};

// Measures a keyframe's health. Caller holds the map mutex.
KeyframeHealth measure_keyframe(const KeyFrame& keyframe, int tracked) AIE_REQUIRES(map_data);

struct MapHealthParams {
  // The map is collapsing once its points have come closer than the camera's
  // motion explains by more than this factor in all (a scale halved).
  double shrink_factor = 2.0;
  // A keyframe with fewer points says nothing (its median is noise).
  int min_points = 20;
  // Two keyframes are compared only where the view they share holds at least
  // this share of each one's points: over a sliver (keyframes a second apart
  // on a turn) the two medians are of different parts of the scene and of a
  // few stray points, and one step read as a 2.4x collapse.
  double min_shared_share = 0.5;
  // The map's reference distance: the median over its first keyframes
  // spanning this long (reported with a detection, not used by the rule).
  double reference_s = 1.0;
};

struct CollapseVerdict {
  std::string reason;       // "scale_shrink"
  double depth_ratio = 0;   // the keyframe's median distance over the map's reference
  double unexplained = 0;   // the shrink the camera's motion does not explain, as a factor
};

// Fed by tracking with each keyframe of one map, in order.
class MapHealthMonitor {
 public:
  explicit MapHealthMonitor(uint64_t map_id, const MapHealthParams& params = {}) : params_(params), map_id_(map_id) {}
  // A verdict when the map is collapsing (from then on every keyframe gives one).
  std::optional<CollapseVerdict> observe_keyframe(const KeyframeHealth& health);
  uint64_t map_id() const { return map_id_; }
  // The shrink accumulated so far, as a factor (1: none).
  double unexplained_shrink() const;
  double reference_range() const { return reference_range_; }

 private:
  MapHealthParams params_;
  uint64_t map_id_ = 0;
  bool has_previous_ = false;
  KeyframeHealth previous_;
  double log_shrink_ = 0;  // the CUSUM, in log scale
  double first_timestamp_ = -1;
  std::vector<double> early_ranges_;
  double reference_range_ = 0;
};

}  // namespace aie::slam
