// Similarity transforms (Sim(3): scale, rotation, translation) and their
// estimation between two keyframes' views of the same points: Horn's closed
// form on three points inside RANSAC, with inliers counted by reprojection
// both ways (loop closing; map merging reuses it).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "aie/slam/data/camera_geometry.hpp"

namespace aie::slam {

// x -> s R x + t.
struct Sim3 {
  double s = 1;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Sim3() = default;
  Sim3(double scale, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation)
      : s(scale), R(rotation), t(translation) {}
  // A rigid transform as a similarity of scale 1.
  explicit Sim3(const Eigen::Isometry3d& T) : s(1), R(T.rotation()), t(T.translation()) {}

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return s * (R * x) + t; }
  Sim3 operator*(const Sim3& o) const { return {s * o.s, R * o.R, s * (R * o.t) + t}; }
  Sim3 inverse() const {
    const Eigen::Matrix3d Rt = R.transpose();
    return {1.0 / s, Rt, -(Rt * t) / s};
  }
  // The rigid pose a keyframe keeps: the same rotation, the translation in
  // the world's scale (a world->camera Sim(3) [sR | t] and [R | t/s] project
  // every point to the same pixel).
  Eigen::Isometry3d rigid() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = t / s;
    return T;
  }
};

// The similarity that maps p2[i] onto p1[i] in the least-squares sense
// (Horn 1987, closed form with unit quaternions; the scale is Horn's
// asymmetric one, from the second set to the first). Needs three points or
// more that are not collinear; returns false otherwise.
bool horn_sim3(const std::vector<Eigen::Vector3d>& p1, const std::vector<Eigen::Vector3d>& p2, Sim3& S12);

// One correspondence between two keyframes: the point as each camera sees it
// (its position in that camera's frame), and where each observed it
// (undistorted pixels) with the variance of its pyramid level.
struct Sim3Match {
  Eigen::Vector3d p1, p2;
  Eigen::Vector2d x1, x2;
  double sigma2_1 = 1, sigma2_2 = 1;
};

struct Sim3RansacParams {
  int max_iterations = 300;
  int min_inliers = 20;
  double probability = 0.99;  // of drawing one all-inlier sample, for the early stop
  double chi2 = 9.21;         // 99% of chi-square with 2 dof, per image, scaled by the level's sigma2
  uint64_t seed = 0;
};

struct Sim3Estimate {
  bool ok = false;  // at least min_inliers inliers
  Sim3 S12;         // camera 2 -> camera 1
  std::vector<bool> inlier;
  int inliers = 0;
};

// Whether S12 reprojects a match within chi2 in both images.
bool sim3_inlier(const Sim3& S12, const Sim3Match& m, const CameraGeometry& cam1, const CameraGeometry& cam2,
                 double chi2);

// RANSAC over minimal samples of three matches (seeded: deterministic for a
// seed); the best hypothesis is refitted on all its inliers by the same closed
// form and its inliers counted again.
Sim3Estimate estimate_sim3_ransac(const std::vector<Sim3Match>& matches, const CameraGeometry& cam1,
                                  const CameraGeometry& cam2, const Sim3RansacParams& params);

}  // namespace aie::slam
