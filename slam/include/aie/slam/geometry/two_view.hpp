// Two-view geometry for monocular initialisation: homography and fundamental
// matrix estimated in parallel by RANSAC, model selection by score ratio,
// motion recovery and triangulation with parallax and reprojection checks.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <vector>

#include "aie/slam/types.hpp"

namespace aie::slam {

// Linear (DLT) triangulation from two projection matrices (3x4, pixels).
// Returns nullopt when the solution is at infinity or not finite.
std::optional<Eigen::Vector3d> triangulate(const Eigen::Matrix<double, 3, 4>& P1, const Eigen::Matrix<double, 3, 4>& P2,
                                           const Eigen::Vector2d& x1, const Eigen::Vector2d& x2);

// Homography H21 (x2 ~ H21 x1) and fundamental F21 (x2^T F21 x1 = 0) from >= 4 / >= 8
// correspondences, with Hartley normalisation.
Eigen::Matrix3d homography_dlt(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2);
Eigen::Matrix3d fundamental_8point(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2);

struct TwoViewParams {
  double sigma = 1.0;  // pixel noise at level 0
  int ransac_iterations = 200;
  double min_parallax_deg = 1.0;
  int min_triangulated = 50;
  double homography_ratio = 0.45;  // choose H when SH / (SH + SF) > this
  uint64_t seed = 0;
  // When the chosen model's motions are ambiguous, try the other model's.
  bool try_other_model_when_ambiguous = true;
};

struct TwoViewResult {
  bool ok = false;
  InitFailure failure = InitFailure::TooFewMatches;
  bool used_homography = false;
  double score_h = 0, score_f = 0;
  Eigen::Matrix3d R21 = Eigen::Matrix3d::Identity();  // camera 1 -> camera 2
  Eigen::Vector3d t21 = Eigen::Vector3d::Zero();      // unit norm
  std::vector<Eigen::Vector3d> points;  // per correspondence, in camera 1's frame
  std::vector<bool> triangulated;       // per correspondence
  int triangulated_count = 0;
  double parallax_deg = 0;
};

// x1[i] <-> x2[i] are undistorted pixel correspondences, K the pinhole matrix.
TwoViewResult reconstruct_two_view(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2,
                                   const Eigen::Matrix3d& K, const TwoViewParams& params);

}  // namespace aie::slam
