#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>

#include "aie/slam/geometry/sim3.hpp"

namespace aie::slam {

bool horn_sim3(const std::vector<Eigen::Vector3d>& p1, const std::vector<Eigen::Vector3d>& p2, Sim3& S12) {
  const size_t n = p1.size();
  if (n < 3 || p2.size() != n) return false;
  Eigen::Vector3d c1 = Eigen::Vector3d::Zero(), c2 = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    c1 += p1[i];
    c2 += p2[i];
  }
  c1 /= static_cast<double>(n);
  c2 /= static_cast<double>(n);
  // M(a, b) = sum of r2_a r1_b over the centred points.
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  double norm2 = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d r1 = p1[i] - c1, r2 = p2[i] - c2;
    M += r2 * r1.transpose();
    norm2 += r2.squaredNorm();
  }
  if (!(norm2 > 1e-18)) return false;
  const double Sxx = M(0, 0), Sxy = M(0, 1), Sxz = M(0, 2), Syx = M(1, 0), Syy = M(1, 1), Syz = M(1, 2), Szx = M(2, 0),
               Szy = M(2, 1), Szz = M(2, 2);
  // The unit quaternion that maximises sum r1 . (q r2 q*) is the eigenvector
  // of N with the largest eigenvalue.
  Eigen::Matrix4d N;
  N << Sxx + Syy + Szz, Syz - Szy, Szx - Sxz, Sxy - Syx,  //
      Syz - Szy, Sxx - Syy - Szz, Sxy + Syx, Szx + Sxz,   //
      Szx - Sxz, Sxy + Syx, -Sxx + Syy - Szz, Syz + Szy,  //
      Sxy - Syx, Szx + Sxz, Syz + Szy, -Sxx - Syy + Szz;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(N);
  if (eig.info() != Eigen::Success) return false;
  // Collinear points leave the rotation about their line undetermined: the
  // two largest eigenvalues coincide.
  const Eigen::Vector4d ev = eig.eigenvalues();
  if (ev(3) - ev(2) < 1e-12 * std::max(1.0, std::abs(ev(3)))) return false;
  const Eigen::Vector4d q = eig.eigenvectors().col(3);
  const Eigen::Matrix3d R = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized().toRotationMatrix();
  double dot = 0;
  for (size_t i = 0; i < n; ++i) dot += (p1[i] - c1).dot(R * (p2[i] - c2));
  const double s = dot / norm2;
  if (!(s > 0) || !std::isfinite(s)) return false;
  S12 = Sim3(s, R, c1 - s * (R * c2));
  return true;
}

bool sim3_inlier(const Sim3& S12, const Sim3Match& m, const CameraGeometry& cam1, const CameraGeometry& cam2,
                 double chi2) {
  const Eigen::Vector3d q1 = S12 * m.p2;
  if (q1.z() <= 0) return false;
  if ((cam1.project(q1) - m.x1).squaredNorm() > chi2 * m.sigma2_1) return false;
  const Eigen::Vector3d q2 = S12.inverse() * m.p1;
  if (q2.z() <= 0) return false;
  return (cam2.project(q2) - m.x2).squaredNorm() <= chi2 * m.sigma2_2;
}

namespace {

int count_inliers(const Sim3& S12, const std::vector<Sim3Match>& matches, const CameraGeometry& cam1,
                  const CameraGeometry& cam2, double chi2, std::vector<bool>& inlier) {
  inlier.assign(matches.size(), false);
  int n = 0;
  for (size_t i = 0; i < matches.size(); ++i)
    if (sim3_inlier(S12, matches[i], cam1, cam2, chi2)) {
      inlier[i] = true;
      ++n;
    }
  return n;
}

}  // namespace

Sim3Estimate estimate_sim3_ransac(const std::vector<Sim3Match>& matches, const CameraGeometry& cam1,
                                  const CameraGeometry& cam2, const Sim3RansacParams& params) {
  Sim3Estimate best;
  const size_t n = matches.size();
  if (n < 3 || static_cast<int>(n) < params.min_inliers) return best;
  std::mt19937_64 rng(params.seed);
  std::uniform_int_distribution<size_t> pick(0, n - 1);
  std::vector<bool> inlier;
  int iterations = params.max_iterations;
  std::vector<Eigen::Vector3d> a(3), b(3);
  for (int it = 0; it < iterations; ++it) {
    size_t idx[3];
    idx[0] = pick(rng);
    do idx[1] = pick(rng);
    while (idx[1] == idx[0]);
    do idx[2] = pick(rng);
    while (idx[2] == idx[0] || idx[2] == idx[1]);
    for (int k = 0; k < 3; ++k) {
      a[k] = matches[idx[k]].p1;
      b[k] = matches[idx[k]].p2;
    }
    Sim3 S;
    if (!horn_sim3(a, b, S)) continue;
    const int count = count_inliers(S, matches, cam1, cam2, params.chi2, inlier);
    if (count <= best.inliers) continue;
    best.inliers = count;
    best.S12 = S;
    best.inlier = inlier;
    // Fewer iterations once a good share of inliers is seen.
    const double w = static_cast<double>(count) / n;
    const double all_inlier = w * w * w;
    if (all_inlier > 1 - 1e-12) break;
    const double needed = std::log(1 - params.probability) / std::log(1 - all_inlier);
    if (std::isfinite(needed)) iterations = std::min(params.max_iterations, static_cast<int>(std::ceil(needed)));
  }
  if (best.inliers < 3) return Sim3Estimate();
  // Refit on every inlier of the best hypothesis.
  std::vector<Eigen::Vector3d> in1, in2;
  for (size_t i = 0; i < n; ++i)
    if (best.inlier[i]) {
      in1.push_back(matches[i].p1);
      in2.push_back(matches[i].p2);
    }
  Sim3 refit;
  if (horn_sim3(in1, in2, refit)) {
    const int count = count_inliers(refit, matches, cam1, cam2, params.chi2, inlier);
    if (count >= best.inliers) {
      best.S12 = refit;
      best.inliers = count;
      best.inlier = inlier;
    }
  }
  best.ok = best.inliers >= params.min_inliers;
  return best;
}

}  // namespace aie::slam
