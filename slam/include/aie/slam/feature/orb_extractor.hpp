// ORB features on a scale pyramid, spread over the image with a quadtree and
// per-cell adaptive FAST thresholds (ORB-SLAM's scheme), with rotated BRIEF
// descriptors from a fixed, seeded sampling pattern.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace aie::slam {

struct OrbParams {
  int features = 1000;
  int levels = 8;
  double scale_factor = 1.2;
  int ini_fast = 20;
  int min_fast = 7;
};

class OrbExtractor {
 public:
  explicit OrbExtractor(const OrbParams& params);  // throws std::invalid_argument
  // gray: CV_8UC1. Keypoints are in level-0 pixels, octave = pyramid level,
  // angle in degrees; descriptors are N x 32 CV_8U.
  void extract(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) const;
  const OrbParams& params() const { return params_; }
  // Features wanted per level (geometric in the scale, summing to params.features).
  const std::vector<int>& features_per_level() const { return features_per_level_; }

  static constexpr int kPatchSize = 31;
  static constexpr int kHalfPatch = 15;
  static constexpr int kEdgeThreshold = 19;  // covers the rotated BRIEF pattern

 private:
  OrbParams params_;
  std::vector<int> features_per_level_;
  std::vector<double> scale_;
  std::vector<cv::Point> pattern_;  // 256 point pairs, stored as 512 points
  std::vector<std::vector<cv::Point>> rotated_patterns_;
  std::vector<int> umax_;           // half-widths of the circular orientation patch
};

// Keeps the strongest keypoints, up to `wanted`, one per quadtree leaf.
std::vector<cv::KeyPoint> quadtree_distribute(const std::vector<cv::KeyPoint>& candidates, int min_x, int max_x,
                                              int min_y, int max_y, int wanted);

}  // namespace aie::slam
