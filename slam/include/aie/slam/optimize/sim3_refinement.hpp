// The Sim(3) between two keyframes refined in Ceres by the reprojection
// errors of the matched points in both images (ORB-SLAM's OptimizeSim3): the
// closed-form estimate fits 3-D points, whose depth errors it weighs as much
// as their image errors; the images are what was measured.
#pragma once

#include <vector>

#include "aie/slam/data/camera_geometry.hpp"
#include "aie/slam/geometry/sim3.hpp"

namespace aie::slam {

// Refines S12 over the matches flagged in `inlier` (Huber at sqrt(chi2)),
// drops those beyond chi2 in either image, and refines again on the rest
// when any were dropped. Updates `inlier`; returns the inliers left.
int refine_sim3(const std::vector<Sim3Match>& matches, std::vector<bool>& inlier, Sim3& S12,
                const CameraGeometry& cam1, const CameraGeometry& cam2, double chi2 = 10.0);

// Local optimisation of a RANSAC estimate (LO-RANSAC, in pixels): the
// similarity from three noisy 3-D points explains only part of the matches
// that agree with the truth, so it is refined on its inliers in both images,
// then every match the refined one explains at `chi2` is taken and it is
// refined again, while that gains matches (at most `rounds` times). Updates
// `estimate` (S12, inlier, inliers; not ok) only where it gains; returns the
// inliers.
int polish_sim3(const std::vector<Sim3Match>& matches, Sim3Estimate& estimate, const CameraGeometry& cam1,
                const CameraGeometry& cam2, double chi2 = 9.21, int rounds = 3);

// Sim(3) as 7 parameters (angle-axis, translation, log scale) and back.
void sim3_to_params(const Sim3& S, double* params);
Sim3 params_to_sim3(const double* params);

}  // namespace aie::slam
