// Every optimisation of the core, in Ceres: pose-only optimisation of a frame,
// local bundle adjustment around a keyframe and the full BA after initialisation.
// Poses are world->camera, parametrised as angle-axis + translation.
#pragma once

#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <memory>
#include <unordered_set>
#include <vector>

#include "aie/slam/data/map_lock.hpp"

namespace aie::slam {

struct Frame;
class KeyFrame;
class MapPoint;
class Map;

constexpr double kChi2Mono = 5.991;  // 95% of chi-square with 2 dof

// Optimises frame.T_cw against its matched map points (4 rounds, Huber loss,
// outliers re-classified each round). Sets frame.outlier. Returns inliers.
// Caller holds the map mutex.
int optimize_pose(Frame& frame) AIE_REQUIRES(map_data);

// A bundle adjustment problem copied out of the map so that it can be solved
// without holding the map mutex, then written back.
class BundleAdjuster {
 public:
  // Local BA around `keyframe`: it and its covisible keyframes are optimised,
  // keyframes that also see the local points are fixed. Caller holds the lock.
  void collect_local(const Map& map, KeyFrame& keyframe, uint64_t mark, int window = 12) AIE_REQUIRES(map_data);
  // The same over a given set of keyframes (distinct, alive; map merging's
  // welding BA, both sides of the seam): they and their points are
  // optimised, the other keyframes that see those points are fixed.
  void collect_keyframes(const Map& map, const std::vector<KeyFrame*>& local, uint64_t mark) AIE_REQUIRES(map_data);
  // Every keyframe and point of the map; the origin keyframe is fixed. Caller
  // holds the lock.
  void collect_global(const Map& map) AIE_REQUIRES(map_data);
  // Two passes: `first_iterations` with Huber, outliers dropped, then
  // `second_iterations` without. No lock needed: it touches only the copy
  // (the analysis checks that it reads no map data). When `abort` is given and
  // becomes true (tracking has a new keyframe waiting), the solver stops after
  // its current iteration, keeps what it reached and skips the second pass.
  // Returns false when it was cut short.
  bool solve(int first_iterations, int second_iterations, const std::atomic<bool>* abort = nullptr);
  // Writes poses and points back (skipping culled ones) and erases the
  // observations that stayed outliers. Caller holds the lock. Returns the
  // number of observations erased.
  int apply(Map& map) AIE_REQUIRES(map_data);

  // Whether the problem holds this keyframe / point (the global BA after a
  // loop moves what was added while it ran by what it holds).
  bool holds(const KeyFrame* keyframe) const;
  bool holds(const MapPoint* point) const;

  size_t keyframe_count() const { return poses_.size(); }
  size_t point_count() const { return points_.size(); }
  size_t observation_count() const { return observations_.size(); }

 private:
  struct PoseBlock {
    std::shared_ptr<KeyFrame> keyframe;
    double params[6];
    bool fixed;
  };
  struct PointBlock {
    std::shared_ptr<MapPoint> point;
    double params[3];
  };
  struct Observation {
    int pose, point, keypoint;
    double u, v, sqrt_info;
    bool outlier = false;
  };
  std::vector<PoseBlock> poses_;
  std::vector<PointBlock> points_;
  std::vector<Observation> observations_;
  // Indexes of poses_ / points_, filled by the first holds() after a collect.
  mutable std::unordered_set<const KeyFrame*> held_keyframes_;
  mutable std::unordered_set<const MapPoint*> held_points_;
  double fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0;
};

// Pose <-> angle-axis + translation.
void pose_to_params(const Eigen::Isometry3d& T, double* params);
Eigen::Isometry3d params_to_pose(const double* params);

}  // namespace aie::slam
