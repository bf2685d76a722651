// A textured box room rendered by ray casting, with known camera poses: the
// SLAM tests' ground truth until (and besides) the simulator.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <vector>

#include "aie/camera/pinhole_camera.hpp"
#include "aie/slam/types.hpp"

namespace aie::slam::test {

struct TexturedPlane {
  Eigen::Vector3d origin, u_axis, v_axis;  // u, v unit axes spanning the plane
  double u_size, v_size;                   // metres
  cv::Mat texture;                         // CV_8U, covers u_size x v_size
};

class SyntheticRoom {
 public:
  // A room of size x, y, z metres centred at the origin (floor at z = 0).
  SyntheticRoom(double size_x, double size_y, double size_z, unsigned seed);
  // A corridor along x from 0 to `length`: a wall at y = 1.5 (z from 0 to
  // 2.5) and a floor at z = 0 (y from -0.5 to 1.5), each textured with one
  // tile repeated every `period` metres along x: look-alike places.
  static SyntheticRoom repetitive_corridor(double length, double period, unsigned seed);
  // Renders the view of a camera with pose T_world_cam (x right, y down, z forward).
  cv::Mat render(const aie::camera::PinholeCamera& camera, const Eigen::Isometry3d& T_world_cam) const;

 private:
  SyntheticRoom() = default;
  std::vector<TexturedPlane> planes_;
};

aie::camera::PinholeCamera test_camera();  // 640x480, f = 450, 20 fps, no distortion

// Camera poses on a circle of `radius` at 1.5 m height, looking outwards and
// ahead; speed ~ radius * 2 pi / period.
std::vector<StampedPose> circle_trajectory(int frames, double fps, double radius, double period_s);

// Camera poses along repetitive_corridor's x axis at `speed` m/s from x = 0.6,
// 1 m high, looking at the wall and down at the floor (0.5 rad below level).
std::vector<StampedPose> corridor_walk(int frames, double fps, double speed);

// Sim(3) Umeyama alignment of estimated positions onto ground truth (matched
// by timestamp within 1 ms). Returns ATE RMS in ground-truth units; matched = pairs used.
double ate_rms_sim3(const std::vector<StampedPose>& estimate, const std::vector<StampedPose>& truth, int* matched);

}  // namespace aie::slam::test
