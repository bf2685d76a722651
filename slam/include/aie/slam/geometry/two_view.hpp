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
  // ...and take it only when its translation is nearer the ambiguous model's
  // best motion than any rival's. The fundamental matrix is degenerate on a
  // plane, so where the homography cannot tell a plane's two motions apart it
  // can land on either (docs/design/0009-plane-third-view.md).
  bool other_model_must_agree = true;
};

// A motion that explains the model's inliers about as well as its best one.
struct RivalMotion {
  Eigen::Matrix3d R21 = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t21 = Eigen::Vector3d::Zero();
};

// The rival whose translation direction is nearest t21 (the angle between the
// directions); -1 when there are none.
int nearest_rival(const std::vector<RivalMotion>& rivals, const Eigen::Vector3d& t21);

// One motion hypothesis with the points it triangulates.
struct TwoViewMotion {
  Eigen::Matrix3d R21 = Eigen::Matrix3d::Identity();  // camera 1 -> camera 2
  Eigen::Vector3d t21 = Eigen::Vector3d::Zero();      // unit norm
  std::vector<Eigen::Vector3d> points;  // per correspondence, in camera 1's frame
  std::vector<bool> triangulated;       // per correspondence
  int triangulated_count = 0;
  double parallax_deg = 0;
};

// The motion found (when ok), and why not otherwise.
struct TwoViewResult : TwoViewMotion {
  bool ok = false;
  InitFailure failure = InitFailure::TooFewMatches;
  bool used_homography = false;
  double score_h = 0, score_f = 0;
  // With failure Ambiguous: the motions that each passed every check and
  // explain the inliers about equally well, best first (empty when the best
  // itself failed one). Two views of a plane always leave two.
  std::vector<TwoViewMotion> ambiguous_motions;
  // Whenever the chosen model's motions were ambiguous (also when the other
  // model stood in): its motions within the ambiguity ratio of the best, best
  // first, whether or not they pass the parallax and count checks.
  std::vector<RivalMotion> rivals;
  bool other_model_refused = false;  // the other model's motion was nearer a rival than the best (failure Ambiguous)
};

// Makes `m` the result's motion (R21, t21, points, counts, parallax).
void set_motion(TwoViewResult& result, const TwoViewMotion& m);

// Deciding an ambiguous reconstruction with a third view of the same points:
// x3[i] is correspondence i in it (undistorted pixels) and inv_sigma2[i] its
// weight, 0 where the third view does not see it. Each of the two best
// motions' points poses the view by PnP; a motion is chosen when its inliers
// (chi2 5.991) reach params.min_triangulated, the other's share of inliers
// (among its points the view sees) is below kThirdViewRatio of its own, and
// its parallax reaches params.min_parallax_deg. Nothing is chosen when either
// candidate has fewer than 20 points in the view or PnP fails on it.
struct ThirdViewChoice {
  int motion = -1;           // index into ambiguous_motions; -1: undecided
  int support[2] = {0, 0};   // inliers of ambiguous_motions[0], [1]; -1: too few seen, or PnP failed
  double share[2] = {0, 0};  // the same over the points of each that the view sees
};
constexpr double kThirdViewRatio = 0.75;
ThirdViewChoice choose_by_third_view(const TwoViewResult& result, const std::vector<Eigen::Vector2d>& x3,
                                     const std::vector<double>& inv_sigma2, const Eigen::Matrix3d& K,
                                     const TwoViewParams& params);

// x1[i] <-> x2[i] are undistorted pixel correspondences, K the pinhole matrix.
// sigma_scale2[i] scales params.sigma^2 for correspondence i (the pyramid
// level's scale squared, for matches off level 0); empty: 1 for all. Throws
// std::invalid_argument when it is neither empty nor one per correspondence.
TwoViewResult reconstruct_two_view(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2,
                                   const Eigen::Matrix3d& K, const TwoViewParams& params,
                                   const std::vector<double>& sigma_scale2 = {});

}  // namespace aie::slam
