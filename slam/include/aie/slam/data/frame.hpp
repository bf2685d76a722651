// A tracked image: its features (shared with the keyframe made from it) and
// the map points they were matched to.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "aie/place/vocabulary.hpp"
#include "aie/slam/data/camera_geometry.hpp"

namespace aie::slam {

class MapPoint;
class KeyFrame;

// Buckets keypoints by undistorted position for radius queries.
class FeatureGrid {
 public:
  static constexpr int kCols = 64;
  static constexpr int kRows = 48;
  void build(const std::vector<Eigen::Vector2d>& points, const CameraGeometry& camera);
  // Indices of the keypoints within radius r of (x, y) with level in [min_level, max_level]
  // (max_level < 0: any), in increasing index order.
  std::vector<int> query(double x, double y, double r, int min_level, int max_level,
                         const std::vector<Eigen::Vector2d>& points,
                         const std::vector<cv::KeyPoint>& keypoints) const;

 private:
  double min_x_ = 0, min_y_ = 0, inv_cell_w_ = 1, inv_cell_h_ = 1;
  std::vector<std::vector<int>> cells_;
};

// Immutable after extraction; shared by the frame and its keyframe.
struct Features {
  std::vector<cv::KeyPoint> keypoints;       // as detected (distorted), level-0 pixels; octave = level
  std::vector<Eigen::Vector2d> undistorted;  // ideal pinhole pixels
  cv::Mat descriptors;                       // N x 32, CV_8U
  FeatureGrid grid;
  size_t size() const { return keypoints.size(); }
};

// A view's bag of words and its direct index (descriptors grouped by their
// vocabulary node kWordsLevelsUp levels above the words), computed once.
struct ViewWords {
  aie::place::BowVector bow;
  aie::place::FeatureVector direct;
};
// ORB-SLAM's direct-index level: with our 5-level vocabulary, depth 2.
constexpr int kWordsLevelsUp = 3;

struct Frame {
  uint64_t id = 0;
  double timestamp = 0;
  std::shared_ptr<const CameraGeometry> camera;
  std::shared_ptr<const ScalePyramid> pyramid;
  std::shared_ptr<const Features> features;
  std::vector<std::shared_ptr<MapPoint>> map_points;  // per keypoint, null when unmatched
  std::vector<bool> outlier;                          // per keypoint, set by pose optimisation
  Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();  // world -> camera
  std::shared_ptr<KeyFrame> reference_keyframe;
  bool enhanced = false;  // FrameInfo::enhanced
  std::shared_ptr<const ViewWords> words;  // computed only where needed (relocalisation)

  size_t size() const { return features ? features->size() : 0; }
  Eigen::Vector3d camera_center() const { return T_cw.inverse().translation(); }
  int matched_inliers() const;
};

// Drops the matches that pose optimisation flagged as outliers and clears the flags.
void discard_outliers(Frame& frame);

}  // namespace aie::slam
