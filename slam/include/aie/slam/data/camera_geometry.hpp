// The camera as the SLAM core sees it: ideal pinhole intrinsics for undistorted
// keypoints, the bounds of the undistorted image and the scale pyramid.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "aie/camera/pinhole_camera.hpp"

namespace aie::slam {

struct ScalePyramid {
  ScalePyramid(int levels, double scale_factor);
  int levels;
  double scale_factor;
  double log_scale_factor;
  std::vector<double> scale;       // scale[l] = factor^l
  std::vector<double> inv_scale;
  std::vector<double> sigma2;      // scale^2: variance of a keypoint position at that level
  std::vector<double> inv_sigma2;
};

struct CameraGeometry {
  explicit CameraGeometry(const aie::camera::PinholeCamera& camera);
  aie::camera::PinholeCamera camera;
  double fx, fy, cx, cy;
  Eigen::Matrix3d K;
  // Bounds of the undistorted image (pixels); keypoints are stored undistorted.
  double min_x, max_x, min_y, max_y;

  Eigen::Vector2d project(const Eigen::Vector3d& p_cam) const {
    return {fx * p_cam.x() / p_cam.z() + cx, fy * p_cam.y() / p_cam.z() + cy};
  }
  bool in_image(const Eigen::Vector2d& px) const {
    return px.x() >= min_x && px.x() < max_x && px.y() >= min_y && px.y() < max_y;
  }
  Eigen::Vector3d unproject_normalized(const Eigen::Vector2d& px) const {
    return {(px.x() - cx) / fx, (px.y() - cy) / fy, 1.0};
  }
};

}  // namespace aie::slam
