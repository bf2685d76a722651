// Pinhole camera with OpenCV's radial-tangential (plumb bob) distortion model,
// and the ORB-SLAM3 YAML calibration format.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace aie::camera {

struct PinholeCamera {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;  // OpenCV radial-tangential
  double fps = 0;
  bool rgb = false;  // ORB-SLAM3 Camera.RGB (colour order of the source images)

  bool has_distortion() const;
  // Camera frame (x right, y down, z forward) -> distorted pixel. p_cam.z() must be > 0.
  Eigen::Vector2d project(const Eigen::Vector3d& p_cam) const;
  // Ideal (undistorted) pinhole pixel -> distorted pixel.
  Eigen::Vector2d distort(const Eigen::Vector2d& ideal_px) const;
  // Distorted pixel -> ideal pinhole pixel (iterative inverse of distort()).
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted_px) const;
  // Distorted pixel -> ray in the camera frame with z = 1.
  Eigen::Vector3d unproject(const Eigen::Vector2d& distorted_px) const;
  Eigen::Matrix3d K() const;
};

// Reads ORB-SLAM3 calibration YAML: the old keys (Camera.fx, Camera.k1, ...) and
// the v1.0 keys (Camera1.fx, Camera1.k1, Camera.width, ...). Throws
// std::runtime_error naming the file and the missing or bad key, and for a
// calibration that cannot be a camera: a focal length that is not positive,
// a principal point more than an image size outside the image, or a radial
// distortion that folds back inside the image (two radii map to one, so the
// image cannot be undistorted).
PinholeCamera load_camera_yaml(const std::string& path);

// The radius, in pixels from the principal point, at which the radial
// distortion folds back (its derivative reaches zero) before it reaches the
// image's farthest corner; negative when it does not fold inside the image.
double distortion_fold_radius_px(const PinholeCamera& cam);

// What is possible but unlikely for a real camera, one sentence each: a
// principal point far from the centre, very unequal focal lengths, a field
// of view under 5 or over 150 degrees, a distortion that moves the image's
// corner to under half or over twice its radius.
std::vector<std::string> calibration_warnings(const PinholeCamera& cam);
// Writes ORB-SLAM3 v1.0 style YAML (File.version "1.0", Camera.type PinHole).
// Throws std::runtime_error when the file cannot be written.
void save_camera_yaml(const PinholeCamera& cam, const std::string& path);
// The paper's BlueROV2 calibration (eqs. 11-12): 640x480 at 20 fps.
PinholeCamera paper_camera(bool with_distortion);

}  // namespace aie::camera
