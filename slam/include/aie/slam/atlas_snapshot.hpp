// The whole atlas as plain values: what a map file holds (slam/io writes and
// reads it) and what System::export_atlas() / adopt_atlas() exchange. Only
// the live keyframes and points are in it; what can be recomputed exactly
// from it is left out (undistorted keypoints, the feature grid, the
// spanning tree's child lists, the bags of words).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "aie/camera/pinhole_camera.hpp"

namespace aie::slam {

struct KeyFrameSnapshot {
  uint64_t id = 0;
  uint64_t frame_id = 0;  // of the run that made it
  double timestamp = 0;
  Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
  std::vector<cv::KeyPoint> keypoints;  // as detected (distorted), octave = level
  cv::Mat descriptors;                  // N x 32 CV_8U
  std::vector<int64_t> point_of_keypoint;  // per keypoint: map point id, -1 for none
  bool has_parent = false;
  uint64_t parent_id = 0;                    // spanning tree
  std::map<uint64_t, int> covisibility;      // neighbour id -> shared points
  // Exported only (a file does not hold it: it is recomputed on adoption):
  // the bag of words the keyframe database indexes it under.
  std::map<uint32_t, double> bow;
};

struct MapPointSnapshot {
  uint64_t id = 0;
  uint64_t first_keyframe_id = 0;
  uint64_t reference_keyframe_id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double min_distance = 0, max_distance = 0;
  cv::Mat descriptor;  // 1 x 32 CV_8U
  int visible = 1, found = 1;
  // MapPoint::old_views_without_twin: older keyframes that view the point
  // without holding it, which the keyframe decision counts as covering it.
  int old_views_without_twin = 0;
  std::map<uint64_t, int> observations;  // keyframe id -> keypoint index
};

struct MapSnapshot {
  uint64_t id = 0;
  uint64_t origin_keyframe_id = 0;
  bool coarse_start = false;
  std::vector<KeyFrameSnapshot> keyframes;  // ascending ids
  std::vector<MapPointSnapshot> points;     // ascending ids
};

// The features a map's keypoints were extracted with: a run must use the
// same pyramid (levels, scale factor) to match against them.
struct FeatureSettings {
  int features = 0, levels = 0;
  double scale_factor = 0;
  int ini_fast = 0, min_fast = 0;
};

struct AtlasSnapshot {
  aie::camera::PinholeCamera camera;  // as tracked
  FeatureSettings features;
  uint64_t vocabulary_hash = 0;  // aie::place::Vocabulary::hash(); 0: none
  size_t vocabulary_words = 0;
  std::vector<MapSnapshot> maps;  // in order of creation
  uint64_t active_map_id = 0;
  uint64_t next_keyframe_id = 0, next_point_id = 0;  // ids the atlas would give next
};

// Why a snapshot cannot be used: empty when every id it refers to exists,
// every index is in range, sizes agree and every number is finite. Whatever
// passes can be adopted without fault.
std::string validate(const AtlasSnapshot& snapshot);

// A snapshot that does not fit the system it is given to (another camera,
// pyramid or vocabulary), or that validate() refuses; what() says which.
struct AtlasMismatch : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

}  // namespace aie::slam
