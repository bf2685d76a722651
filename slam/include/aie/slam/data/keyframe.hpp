// Keyframes, map points and the maps that own them. Every mutable field here is
// guarded by the owning Map's mutex; the features themselves are immutable, but
// a culled keyframe drops its pointer to them (under the mutex).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "aie/slam/data/frame.hpp"

namespace aie::slam {

class MapPoint;

class KeyFrame : public std::enable_shared_from_this<KeyFrame> {
 public:
  KeyFrame(uint64_t id, uint64_t map_id, const Frame& frame);

  const uint64_t id;
  const uint64_t map_id;
  const uint64_t frame_id;
  const double timestamp;
  const std::shared_ptr<const CameraGeometry> camera;
  const std::shared_ptr<const ScalePyramid> pyramid;
  // Null once the keyframe is culled: only the trajectory still needs it, through
  // its parent link and T_c_parent_at_cull.
  std::shared_ptr<const Features> features;

  Eigen::Isometry3d T_cw;
  std::vector<std::shared_ptr<MapPoint>> map_points;  // per keypoint
  // Covisibility graph: neighbour id -> (neighbour, shared points).
  std::map<uint64_t, std::pair<KeyFrame*, int>> covisibility;
  // Spanning tree. A culled keyframe keeps only its parent and its pose relative
  // to it (features, point slots and edges are released) so that frames that
  // referenced it still follow the map.
  std::shared_ptr<KeyFrame> parent;
  std::map<uint64_t, KeyFrame*> children;
  Eigen::Isometry3d T_c_parent_at_cull = Eigen::Isometry3d::Identity();
  bool bad = false;
  uint64_t marked_for_local_ba = UINT64_MAX;  // scratch marks of the modules
  uint64_t marked_for_fuse = UINT64_MAX;
  uint64_t marked_for_tracking = UINT64_MAX;

  Eigen::Vector3d camera_center() const { return T_cw.inverse().translation(); }
  // Current world->camera pose, through the parent chain when culled.
  Eigen::Isometry3d pose_cw() const;
  size_t size() const { return features ? features->size() : 0; }
  // Neighbours by decreasing weight (ties by id), at most n (n < 0: all).
  std::vector<KeyFrame*> best_covisibles(int n) const;
  // Map points seen by at least min_observations keyframes.
  int tracked_points(int min_observations) const;
  // Median depth of its map points (0 when none).
  double median_depth() const;
  // Rebuilds the covisibility edges from map point observations (both sides)
  // and sets the spanning-tree parent on the first call.
  void update_connections();
  void erase_connection(uint64_t neighbour_id);
  int point_index(const MapPoint* point) const;
};

class MapPoint {
 public:
  MapPoint(uint64_t id, uint64_t map_id, const Eigen::Vector3d& position, KeyFrame* reference);

  const uint64_t id;
  const uint64_t map_id;
  const uint64_t first_keyframe_id;
  Eigen::Vector3d position;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // mean viewing direction
  double min_distance = 0, max_distance = 0;       // scale-invariance range
  cv::Mat descriptor;                              // 1 x 32, the most central of its observations
  std::map<uint64_t, std::pair<KeyFrame*, int>> observations;  // keyframe id -> (keyframe, keypoint)
  KeyFrame* reference_keyframe;
  int visible = 1;  // times predicted in view by tracking
  int found = 1;    // times actually matched
  bool bad = false;
  uint64_t marked_for_tracking = UINT64_MAX;
  uint64_t marked_for_local_ba = UINT64_MAX;
  uint64_t marked_for_fuse = UINT64_MAX;
  uint64_t marked_local_points = UINT64_MAX;

  void add_observation(KeyFrame* keyframe, int index);
  double found_ratio() const { return static_cast<double>(found) / visible; }
  void update_normal_and_depth();
  void compute_distinctive_descriptor();
  // Pyramid level at which a point at this distance should be detected.
  int predict_level(double distance, const ScalePyramid& pyramid) const;
};

}  // namespace aie::slam
