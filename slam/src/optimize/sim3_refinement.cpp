#include "aie/slam/optimize/sim3_refinement.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <utility>

namespace aie::slam {

void sim3_to_params(const Sim3& S, double* params) {
  ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(S.R.data()), params);
  params[3] = S.t.x();
  params[4] = S.t.y();
  params[5] = S.t.z();
  params[6] = std::log(S.s);
}

Sim3 params_to_sim3(const double* params) {
  Sim3 S;
  ceres::AngleAxisToRotationMatrix(params, ceres::ColumnMajorAdapter3x3(S.R.data()));
  S.t = Eigen::Vector3d(params[3], params[4], params[5]);
  S.s = std::exp(params[6]);
  return S;
}

namespace {

// One match: camera 2's point mapped by S12 into image 1, and camera 1's
// point mapped by S12^-1 into image 2, each whitened by its level's sigma.
struct TwoWayReprojection {
  TwoWayReprojection(const Sim3Match& m, const CameraGeometry& c1, const CameraGeometry& c2) : m_(m), c1_(c1), c2_(c2) {}

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    const T s = ceres::exp(x[6]);
    const T p2[3] = {T(m_.p2.x()), T(m_.p2.y()), T(m_.p2.z())};
    T q1[3];
    ceres::AngleAxisRotatePoint(x, p2, q1);
    for (int k = 0; k < 3; ++k) q1[k] = s * q1[k] + x[3 + k];
    // S^-1 p = R^T (p - t) / s
    const T d[3] = {T(m_.p1.x()) - x[3], T(m_.p1.y()) - x[4], T(m_.p1.z()) - x[5]};
    const T minus_aa[3] = {-x[0], -x[1], -x[2]};
    T q2[3];
    ceres::AngleAxisRotatePoint(minus_aa, d, q2);
    for (int k = 0; k < 3; ++k) q2[k] = q2[k] / s;
    if (q1[2] <= T(1e-9) || q2[2] <= T(1e-9)) return false;
    const double w1 = 1.0 / std::sqrt(m_.sigma2_1), w2 = 1.0 / std::sqrt(m_.sigma2_2);
    residual[0] = w1 * (c1_.fx * q1[0] / q1[2] + c1_.cx - m_.x1.x());
    residual[1] = w1 * (c1_.fy * q1[1] / q1[2] + c1_.cy - m_.x1.y());
    residual[2] = w2 * (c2_.fx * q2[0] / q2[2] + c2_.cx - m_.x2.x());
    residual[3] = w2 * (c2_.fy * q2[1] / q2[2] + c2_.cy - m_.x2.y());
    return true;
  }

  Sim3Match m_;
  const CameraGeometry& c1_;
  const CameraGeometry& c2_;
};

void solve(const std::vector<Sim3Match>& matches, const std::vector<bool>& inlier, double* x,
           const CameraGeometry& cam1, const CameraGeometry& cam2, double chi2, int iterations) {
  ceres::Problem problem;
  for (size_t i = 0; i < matches.size(); ++i) {
    if (!inlier[i]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TwoWayReprojection, 4, 7>(
                                 new TwoWayReprojection(matches[i], cam1, cam2)),
                             new ceres::HuberLoss(std::sqrt(chi2)), x);
  }
  if (problem.NumResidualBlocks() == 0) return;
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
}

}  // namespace

int refine_sim3(const std::vector<Sim3Match>& matches, std::vector<bool>& inlier, Sim3& S12,
                const CameraGeometry& cam1, const CameraGeometry& cam2, double chi2) {
  double x[7];
  sim3_to_params(S12, x);
  solve(matches, inlier, x, cam1, cam2, chi2, 5);
  Sim3 S = params_to_sim3(x);
  int dropped = 0, kept = 0;
  for (size_t i = 0; i < matches.size(); ++i) {
    if (!inlier[i]) continue;
    if (sim3_inlier(S, matches[i], cam1, cam2, chi2)) {
      ++kept;
    } else {
      inlier[i] = false;
      ++dropped;
    }
  }
  if (dropped > 0 && kept >= 3) {
    solve(matches, inlier, x, cam1, cam2, chi2, 10);
    S = params_to_sim3(x);
    kept = 0;
    for (size_t i = 0; i < matches.size(); ++i)
      if (inlier[i]) {
        if (sim3_inlier(S, matches[i], cam1, cam2, chi2))
          ++kept;
        else
          inlier[i] = false;
      }
  }
  S12 = S;
  return kept;
}

int polish_sim3(const std::vector<Sim3Match>& matches, Sim3Estimate& estimate, const CameraGeometry& cam1,
                const CameraGeometry& cam2, double chi2, int rounds) {
  if (estimate.inliers < 3 || estimate.inlier.size() != matches.size()) return estimate.inliers;
  for (int r = 0; r < rounds; ++r) {
    Sim3 S = estimate.S12;
    std::vector<bool> inlier = estimate.inlier;
    if (refine_sim3(matches, inlier, S, cam1, cam2) < 3) break;
    int count = 0;
    for (size_t i = 0; i < matches.size(); ++i) {
      inlier[i] = sim3_inlier(S, matches[i], cam1, cam2, chi2);
      count += inlier[i];
    }
    if (count <= estimate.inliers) break;
    estimate.S12 = S;
    estimate.inlier = std::move(inlier);
    estimate.inliers = count;
  }
  return estimate.inliers;
}

}  // namespace aie::slam
