// Keyframes, map points and the maps that own them. Every mutable field here is
// guarded by the owning Map's mutex, and so is every member function that reads
// one: AIE_GUARDED_BY(map_data) and AIE_REQUIRES(map_data) (data/map_lock.hpp),
// checked by Clang in scripts/thread-safety. The const fields need no lock. The
// features themselves are immutable, but a culled keyframe drops its pointer to
// them (under the mutex).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "aie/slam/data/frame.hpp"
#include "aie/slam/data/map_lock.hpp"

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
  std::shared_ptr<const Features> features AIE_GUARDED_BY(map_data);

  Eigen::Isometry3d T_cw AIE_GUARDED_BY(map_data);
  std::vector<std::shared_ptr<MapPoint>> map_points AIE_GUARDED_BY(map_data);  // per keypoint
  // Covisibility graph: neighbour id -> (neighbour, shared points).
  std::map<uint64_t, std::pair<KeyFrame*, int>> covisibility AIE_GUARDED_BY(map_data);
  // Spanning tree. A culled keyframe keeps only its parent and its pose relative
  // to it (features, point slots and edges are released) so that frames that
  // referenced it still follow the map.
  std::shared_ptr<KeyFrame> parent AIE_GUARDED_BY(map_data);
  std::map<uint64_t, KeyFrame*> children AIE_GUARDED_BY(map_data);
  Eigen::Isometry3d T_c_parent_at_cull AIE_GUARDED_BY(map_data) = Eigen::Isometry3d::Identity();
  bool bad AIE_GUARDED_BY(map_data) = false;
  uint64_t marked_for_local_ba AIE_GUARDED_BY(map_data) = UINT64_MAX;  // scratch marks of the modules
  uint64_t marked_for_fuse AIE_GUARDED_BY(map_data) = UINT64_MAX;
  uint64_t marked_for_tracking AIE_GUARDED_BY(map_data) = UINT64_MAX;
  // Set once by local mapping when it takes the keyframe (the keyframe
  // database indexes the same words); null before.
  std::shared_ptr<const ViewWords> words AIE_GUARDED_BY(map_data);

  Eigen::Vector3d camera_center() const AIE_REQUIRES(map_data) { return T_cw.inverse().translation(); }
  // Current world->camera pose, through the parent chain when culled.
  Eigen::Isometry3d pose_cw() const AIE_REQUIRES(map_data);
  size_t size() const AIE_REQUIRES(map_data) { return features ? features->size() : 0; }
  // Neighbours by decreasing weight (ties by id), at most n (n < 0: all).
  std::vector<KeyFrame*> best_covisibles(int n) const AIE_REQUIRES(map_data);
  // Map points seen by at least min_observations keyframes.
  int tracked_points(int min_observations) const AIE_REQUIRES(map_data);
  // Median depth of its map points (0 when none).
  double median_depth() const AIE_REQUIRES(map_data);
  // Rebuilds the covisibility edges from map point observations (both sides)
  // and sets the spanning-tree parent on the first call.
  void update_connections() AIE_REQUIRES(map_data);
  void erase_connection(uint64_t neighbour_id) AIE_REQUIRES(map_data);
  int point_index(const MapPoint* point) const AIE_REQUIRES(map_data);
};

class MapPoint {
 public:
  MapPoint(uint64_t id, uint64_t map_id, const Eigen::Vector3d& position, KeyFrame* reference);
  // A point loaded from a map file, which keeps the keyframe it was first seen by.
  MapPoint(uint64_t id, uint64_t map_id, const Eigen::Vector3d& position, KeyFrame* reference, uint64_t first_keyframe_id);

  const uint64_t id;
  const uint64_t map_id;
  const uint64_t first_keyframe_id;
  Eigen::Vector3d position AIE_GUARDED_BY(map_data);
  Eigen::Vector3d normal AIE_GUARDED_BY(map_data) = Eigen::Vector3d::Zero();  // mean viewing direction
  double min_distance AIE_GUARDED_BY(map_data) = 0;  // scale-invariance range
  double max_distance AIE_GUARDED_BY(map_data) = 0;
  cv::Mat descriptor AIE_GUARDED_BY(map_data);  // 1 x 32, the most central of its observations
  // keyframe id -> (keyframe, keypoint)
  std::map<uint64_t, std::pair<KeyFrame*, int>> observations AIE_GUARDED_BY(map_data);
  KeyFrame* reference_keyframe AIE_GUARDED_BY(map_data);
  int visible AIE_GUARDED_BY(map_data) = 1;  // times predicted in view by tracking
  int found AIE_GUARDED_BY(map_data) = 1;    // times actually matched
  bool bad AIE_GUARDED_BY(map_data) = false;
  uint64_t marked_for_tracking AIE_GUARDED_BY(map_data) = UINT64_MAX;
  uint64_t marked_for_local_ba AIE_GUARDED_BY(map_data) = UINT64_MAX;
  uint64_t marked_for_fuse AIE_GUARDED_BY(map_data) = UINT64_MAX;
  uint64_t marked_local_points AIE_GUARDED_BY(map_data) = UINT64_MAX;
  // Keyframes older than the local BA window that view the point but in which
  // fusion found no twin of it: a revisit's fresh triangulation of ground the
  // first pass already saw. The keyframe decision counts them as covering it.
  int old_views_without_twin AIE_GUARDED_BY(map_data) = 0;

  void add_observation(KeyFrame* keyframe, int index) AIE_REQUIRES(map_data);
  double found_ratio() const AIE_REQUIRES(map_data) { return static_cast<double>(found) / visible; }
  void update_normal_and_depth() AIE_REQUIRES(map_data);
  void compute_distinctive_descriptor() AIE_REQUIRES(map_data);
  // Pyramid level at which a point at this distance should be detected.
  int predict_level(double distance, const ScalePyramid& pyramid) const AIE_REQUIRES(map_data);
};

}  // namespace aie::slam
