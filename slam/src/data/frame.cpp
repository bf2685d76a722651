#include "aie/slam/data/frame.hpp"

#include <algorithm>
#include <cmath>

#include "aie/slam/data/keyframe.hpp"

namespace aie::slam {

void FeatureGrid::build(const std::vector<Eigen::Vector2d>& points, const CameraGeometry& camera) {
  min_x_ = camera.min_x;
  min_y_ = camera.min_y;
  inv_cell_w_ = kCols / (camera.max_x - camera.min_x);
  inv_cell_h_ = kRows / (camera.max_y - camera.min_y);
  cells_.assign(kCols * kRows, {});
  for (size_t i = 0; i < points.size(); ++i) {
    const int cx = static_cast<int>(std::floor((points[i].x() - min_x_) * inv_cell_w_));
    const int cy = static_cast<int>(std::floor((points[i].y() - min_y_) * inv_cell_h_));
    if (cx < 0 || cx >= kCols || cy < 0 || cy >= kRows) continue;
    cells_[cy * kCols + cx].push_back(static_cast<int>(i));
  }
}

std::vector<int> FeatureGrid::query(double x, double y, double r, int min_level, int max_level,
                                    const std::vector<Eigen::Vector2d>& points,
                                    const std::vector<cv::KeyPoint>& keypoints) const {
  std::vector<int> result;
  if (cells_.empty()) return result;
  const int x0 = std::max(0, static_cast<int>(std::floor((x - r - min_x_) * inv_cell_w_)));
  const int x1 = std::min(kCols - 1, static_cast<int>(std::floor((x + r - min_x_) * inv_cell_w_)));
  const int y0 = std::max(0, static_cast<int>(std::floor((y - r - min_y_) * inv_cell_h_)));
  const int y1 = std::min(kRows - 1, static_cast<int>(std::floor((y + r - min_y_) * inv_cell_h_)));
  if (x0 > x1 || y0 > y1) return result;
  const double r2 = r * r;
  for (int cy = y0; cy <= y1; ++cy) {
    for (int cx = x0; cx <= x1; ++cx) {
      for (int i : cells_[cy * kCols + cx]) {
        const int level = keypoints[i].octave;
        if (level < min_level || (max_level >= 0 && level > max_level)) continue;
        if ((points[i] - Eigen::Vector2d(x, y)).squaredNorm() <= r2) result.push_back(i);
      }
    }
  }
  std::sort(result.begin(), result.end());
  return result;
}

int Frame::matched_inliers() const {
  int n = 0;
  for (size_t i = 0; i < map_points.size(); ++i)
    if (map_points[i] && !outlier[i]) ++n;
  return n;
}

void discard_outliers(Frame& frame) {
  for (size_t i = 0; i < frame.size(); ++i) {
    if (frame.outlier[i]) {
      frame.map_points[i].reset();
      frame.outlier[i] = false;
    }
  }
}

}  // namespace aie::slam
