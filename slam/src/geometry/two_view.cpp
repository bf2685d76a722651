#include "aie/slam/geometry/two_view.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace aie::slam {

std::optional<Eigen::Vector3d> triangulate(const Eigen::Matrix<double, 3, 4>& P1, const Eigen::Matrix<double, 3, 4>& P2,
                                           const Eigen::Vector2d& x1, const Eigen::Vector2d& x2) {
  Eigen::Matrix4d A;
  A.row(0) = x1.x() * P1.row(2) - P1.row(0);
  A.row(1) = x1.y() * P1.row(2) - P1.row(1);
  A.row(2) = x2.x() * P2.row(2) - P2.row(0);
  A.row(3) = x2.y() * P2.row(2) - P2.row(1);
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (std::abs(h(3)) < 1e-12) return std::nullopt;
  const Eigen::Vector3d p = h.head<3>() / h(3);
  if (!p.allFinite()) return std::nullopt;
  return p;
}

namespace {

// Hartley normalisation: zero mean, unit mean absolute deviation per axis.
std::vector<Eigen::Vector2d> normalize(const std::vector<Eigen::Vector2d>& x, Eigen::Matrix3d& T) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : x) mean += p;
  mean /= static_cast<double>(x.size());
  Eigen::Vector2d dev = Eigen::Vector2d::Zero();
  for (const auto& p : x) dev += (p - mean).cwiseAbs();
  dev /= static_cast<double>(x.size());
  const double sx = dev.x() > 1e-12 ? 1.0 / dev.x() : 1.0, sy = dev.y() > 1e-12 ? 1.0 / dev.y() : 1.0;
  T << sx, 0, -mean.x() * sx, 0, sy, -mean.y() * sy, 0, 0, 1;
  std::vector<Eigen::Vector2d> out;
  out.reserve(x.size());
  for (const auto& p : x) out.emplace_back((p.x() - mean.x()) * sx, (p.y() - mean.y()) * sy);
  return out;
}

}  // namespace

Eigen::Matrix3d homography_dlt(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2) {
  Eigen::Matrix3d T1, T2;
  const auto n1 = normalize(x1, T1), n2 = normalize(x2, T2);
  Eigen::MatrixXd A(2 * n1.size(), 9);
  for (size_t i = 0; i < n1.size(); ++i) {
    const double u1 = n1[i].x(), v1 = n1[i].y(), u2 = n2[i].x(), v2 = n2[i].y();
    A.row(2 * i) << 0, 0, 0, -u1, -v1, -1, v2 * u1, v2 * v1, v2;
    A.row(2 * i + 1) << u1, v1, 1, 0, 0, 0, -u2 * u1, -u2 * v1, -u2;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  return T2.inverse() * Hn * T1;
}

Eigen::Matrix3d fundamental_8point(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2) {
  Eigen::Matrix3d T1, T2;
  const auto n1 = normalize(x1, T1), n2 = normalize(x2, T2);
  Eigen::MatrixXd A(n1.size(), 9);
  for (size_t i = 0; i < n1.size(); ++i) {
    const double u1 = n1[i].x(), v1 = n1[i].y(), u2 = n2[i].x(), v2 = n2[i].y();
    A.row(i) << u2 * u1, u2 * v1, u2, v2 * u1, v2 * v1, v2, u1, v1, 1;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd f = svd.matrixV().col(8);
  Eigen::Matrix3d Fn;
  Fn << f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8);
  // Rank 2.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd2(Fn, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d s = svd2.singularValues();
  s(2) = 0;
  Fn = svd2.matrixU() * s.asDiagonal() * svd2.matrixV().transpose();
  return T2.transpose() * Fn * T1;
}

namespace {

constexpr double kChi2OneDof = 3.841;  // 95%, 1 dof: distance to an epipolar line
constexpr double kChi2TwoDof = 5.991;  // 95%, 2 dof: point transfer

double score_homography(const Eigen::Matrix3d& H21, const std::vector<Eigen::Vector2d>& x1,
                        const std::vector<Eigen::Vector2d>& x2, const std::vector<double>& inv_sigma2,
                        std::vector<bool>& inliers) {
  const Eigen::Matrix3d H12 = H21.inverse();
  double score = 0;
  inliers.assign(x1.size(), false);
  for (size_t i = 0; i < x1.size(); ++i) {
    bool in = true;
    const Eigen::Vector3d p2 = H21 * x1[i].homogeneous();
    const Eigen::Vector3d p1 = H12 * x2[i].homogeneous();
    if (std::abs(p2.z()) < 1e-12 || std::abs(p1.z()) < 1e-12) continue;
    const double chi2_in_2 = (p2.hnormalized() - x2[i]).squaredNorm() * inv_sigma2[i];
    const double chi2_in_1 = (p1.hnormalized() - x1[i]).squaredNorm() * inv_sigma2[i];
    if (chi2_in_2 > kChi2TwoDof) in = false; else score += kChi2TwoDof - chi2_in_2;
    if (chi2_in_1 > kChi2TwoDof) in = false; else score += kChi2TwoDof - chi2_in_1;
    inliers[i] = in;
  }
  return score;
}

double score_fundamental(const Eigen::Matrix3d& F21, const std::vector<Eigen::Vector2d>& x1,
                         const std::vector<Eigen::Vector2d>& x2, const std::vector<double>& inv_sigma2,
                         std::vector<bool>& inliers) {
  double score = 0;
  inliers.assign(x1.size(), false);
  for (size_t i = 0; i < x1.size(); ++i) {
    bool in = true;
    const Eigen::Vector3d l2 = F21 * x1[i].homogeneous();
    const Eigen::Vector3d l1 = F21.transpose() * x2[i].homogeneous();
    const double n2 = l2.head<2>().squaredNorm(), n1 = l1.head<2>().squaredNorm();
    if (n2 < 1e-24 || n1 < 1e-24) continue;
    const double e2 = l2.dot(x2[i].homogeneous()), e1 = l1.dot(x1[i].homogeneous());
    const double chi2_in_2 = e2 * e2 / n2 * inv_sigma2[i], chi2_in_1 = e1 * e1 / n1 * inv_sigma2[i];
    // Same score scale as the homography (2-dof constant) so the two compare.
    if (chi2_in_2 > kChi2OneDof) in = false; else score += kChi2TwoDof - chi2_in_2;
    if (chi2_in_1 > kChi2OneDof) in = false; else score += kChi2TwoDof - chi2_in_1;
    inliers[i] = in;
  }
  return score;
}

struct Hypothesis {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

struct CheckResult {
  int good = 0;
  double parallax_deg = 0;
  std::vector<Eigen::Vector3d> points;
  std::vector<bool> good_mask;
};

// Triangulates the inliers for one motion hypothesis; counts points in front of
// both cameras with small reprojection error.
CheckResult check_motion(const Hypothesis& h, const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2,
                         const std::vector<bool>& inliers, const Eigen::Matrix3d& K,
                         const std::vector<double>& max_error2) {
  CheckResult r;
  r.points.assign(x1.size(), Eigen::Vector3d::Zero());
  r.good_mask.assign(x1.size(), false);
  Eigen::Matrix<double, 3, 4> P1 = Eigen::Matrix<double, 3, 4>::Zero(), P2;
  P1.leftCols<3>() = K;
  P2.leftCols<3>() = K * h.R;
  P2.col(3) = K * h.t;
  const Eigen::Vector3d O2 = -h.R.transpose() * h.t;
  std::vector<double> cos_parallax;
  for (size_t i = 0; i < x1.size(); ++i) {
    if (!inliers[i]) continue;
    const auto p = triangulate(P1, P2, x1[i], x2[i]);
    if (!p) continue;
    const Eigen::Vector3d n1 = *p, n2 = *p - O2;
    const double cos_par = n1.dot(n2) / (n1.norm() * n2.norm());
    if (!std::isfinite(cos_par)) continue;
    if (p->z() <= 0 && cos_par < 0.99998) continue;
    const Eigen::Vector3d p2 = h.R * *p + h.t;
    if (p2.z() <= 0 && cos_par < 0.99998) continue;
    if (p->z() <= 0 || p2.z() <= 0) continue;
    const Eigen::Vector3d q1 = K * *p, q2 = K * p2;
    if ((q1.hnormalized() - x1[i]).squaredNorm() > max_error2[i]) continue;
    if ((q2.hnormalized() - x2[i]).squaredNorm() > max_error2[i]) continue;
    cos_parallax.push_back(cos_par);
    r.points[i] = *p;
    ++r.good;
    if (cos_par < 0.99998) r.good_mask[i] = true;
  }
  if (!cos_parallax.empty()) {
    // A low-quantile parallax: robust to a few far points (ORB-SLAM's 50th smallest).
    std::sort(cos_parallax.begin(), cos_parallax.end());
    const size_t idx = std::min<size_t>(50, cos_parallax.size() - 1);
    r.parallax_deg = std::acos(std::clamp(cos_parallax[idx], -1.0, 1.0)) * 180.0 / M_PI;
  }
  return r;
}

std::vector<Hypothesis> motions_from_essential(const Eigen::Matrix3d& E) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Vector3d t = U.col(2);
  t.normalize();
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  Eigen::Matrix3d R1 = U * W * V.transpose(), R2 = U * W.transpose() * V.transpose();
  if (R1.determinant() < 0) R1 = -R1;
  if (R2.determinant() < 0) R2 = -R2;
  return {{R1, t}, {R1, -t}, {R2, t}, {R2, -t}};
}

// Faugeras' decomposition of a calibrated homography into 8 motions; empty when
// the singular values coincide (pure rotation or degenerate scene).
std::vector<Hypothesis> motions_from_homography(const Eigen::Matrix3d& H21, const Eigen::Matrix3d& K) {
  const Eigen::Matrix3d A = K.inverse() * H21 * K;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  const Eigen::Vector3d w = svd.singularValues();
  const double s = U.determinant() * V.determinant();
  const double d1 = w(0), d2 = w(1), d3 = w(2);
  if (d1 / d2 < 1.00001 || d2 / d3 < 1.00001) return {};
  const double a1 = std::sqrt((d1 * d1 - d2 * d2) / (d1 * d1 - d3 * d3));
  const double a3 = std::sqrt((d2 * d2 - d3 * d3) / (d1 * d1 - d3 * d3));
  const double x1[4] = {a1, a1, -a1, -a1}, x3[4] = {a3, -a3, a3, -a3};
  std::vector<Hypothesis> out;
  // d' = d2
  const double st = std::sqrt((d1 * d1 - d2 * d2) * (d2 * d2 - d3 * d3)) / ((d1 + d3) * d2);
  const double ct = (d2 * d2 + d1 * d3) / ((d1 + d3) * d2);
  const double sts[4] = {st, -st, -st, st};
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d Rp;
    Rp << ct, 0, -sts[i], 0, 1, 0, sts[i], 0, ct;
    const Eigen::Matrix3d R = s * U * Rp * V.transpose();
    Eigen::Vector3d tp(x1[i], 0, -x3[i]);
    tp *= d1 - d3;
    Eigen::Vector3d t = U * tp;
    out.push_back({R, t.normalized()});
  }
  // d' = -d2
  const double sp = std::sqrt((d1 * d1 - d2 * d2) * (d2 * d2 - d3 * d3)) / ((d1 - d3) * d2);
  const double cp = (d1 * d3 - d2 * d2) / ((d1 - d3) * d2);
  const double sps[4] = {sp, -sp, -sp, sp};
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d Rp;
    Rp << cp, 0, sps[i], 0, -1, 0, sps[i], 0, -cp;
    const Eigen::Matrix3d R = s * U * Rp * V.transpose();
    Eigen::Vector3d tp(x1[i], 0, x3[i]);
    tp *= d1 + d3;
    Eigen::Vector3d t = U * tp;
    out.push_back({R, t.normalized()});
  }
  return out;
}

}  // namespace

void set_motion(TwoViewResult& result, const TwoViewMotion& m) { static_cast<TwoViewMotion&>(result) = m; }

TwoViewResult reconstruct_two_view(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2,
                                   const Eigen::Matrix3d& K, const TwoViewParams& params,
                                   const std::vector<double>& sigma_scale2) {
  TwoViewResult result;
  const size_t n = x1.size();
  if (!sigma_scale2.empty() && sigma_scale2.size() != n)
    throw std::invalid_argument("reconstruct_two_view: " + std::to_string(sigma_scale2.size()) +
                                " sigma scales for " + std::to_string(n) + " correspondences");
  if (n < 8 || x2.size() != n) {
    result.failure = InitFailure::TooFewMatches;
    return result;
  }
  // Per correspondence: 1 / sigma^2 for the model scores, and the bound of the
  // triangulation's reprojection check (2 sigma). A match off level 0 is as
  // uncertain as its level is coarse.
  std::vector<double> inv_sigma2(n), max_error2(n);
  for (size_t i = 0; i < n; ++i) {
    const double sigma2 = params.sigma * params.sigma * (sigma_scale2.empty() ? 1.0 : sigma_scale2[i]);
    inv_sigma2[i] = 1.0 / sigma2;
    max_error2[i] = 4.0 * sigma2;
  }
  // The same 8-point samples feed both models (and make the run reproducible).
  std::mt19937_64 rng(params.seed);
  std::vector<size_t> all(n);
  std::iota(all.begin(), all.end(), 0);
  std::vector<std::array<size_t, 8>> sets(params.ransac_iterations);
  for (auto& set : sets) {
    std::vector<size_t> pool = all;
    for (int k = 0; k < 8; ++k) {
      std::uniform_int_distribution<size_t> pick(0, pool.size() - 1);
      const size_t j = pick(rng);
      set[k] = pool[j];
      pool[j] = pool.back();
      pool.pop_back();
    }
  }
  double best_h = 0, best_f = 0;
  std::vector<bool> inliers_h, inliers_f, current;
  Eigen::Matrix3d H21 = Eigen::Matrix3d::Identity(), F21 = Eigen::Matrix3d::Zero();
  std::vector<Eigen::Vector2d> s1(8), s2(8);
  for (const auto& set : sets) {
    for (int k = 0; k < 8; ++k) {
      s1[k] = x1[set[k]];
      s2[k] = x2[set[k]];
    }
    const Eigen::Matrix3d H = homography_dlt(s1, s2);
    if (H.allFinite() && std::abs(H.determinant()) > 1e-12) {
      const double sh = score_homography(H, x1, x2, inv_sigma2, current);
      if (sh > best_h) {
        best_h = sh;
        H21 = H;
        inliers_h = current;
      }
    }
    const Eigen::Matrix3d F = fundamental_8point(s1, s2);
    if (F.allFinite()) {
      const double sf = score_fundamental(F, x1, x2, inv_sigma2, current);
      if (sf > best_f) {
        best_f = sf;
        F21 = F;
        inliers_f = current;
      }
    }
  }
  // One refit of each model on all its inliers: the minimal 8-point samples are noisy.
  auto inlier_points = [&](const std::vector<bool>& mask, std::vector<Eigen::Vector2d>& a, std::vector<Eigen::Vector2d>& b) {
    a.clear();
    b.clear();
    for (size_t i = 0; i < mask.size(); ++i)
      if (mask[i]) {
        a.push_back(x1[i]);
        b.push_back(x2[i]);
      }
  };
  std::vector<Eigen::Vector2d> in1, in2;
  inlier_points(inliers_h, in1, in2);
  if (in1.size() >= 8) {
    const Eigen::Matrix3d H = homography_dlt(in1, in2);
    if (H.allFinite() && std::abs(H.determinant()) > 1e-12) {
      const double sh = score_homography(H, x1, x2, inv_sigma2, current);
      if (sh > best_h) {
        best_h = sh;
        H21 = H;
        inliers_h = current;
      }
    }
  }
  inlier_points(inliers_f, in1, in2);
  if (in1.size() >= 8) {
    const Eigen::Matrix3d F = fundamental_8point(in1, in2);
    if (F.allFinite()) {
      const double sf = score_fundamental(F, x1, x2, inv_sigma2, current);
      if (sf > best_f) {
        best_f = sf;
        F21 = F;
        inliers_f = current;
      }
    }
  }
  result.score_h = best_h;
  result.score_f = best_f;
  if (best_h + best_f <= 0) {
    result.failure = InitFailure::TooFewMatches;
    return result;
  }
  const bool use_h = best_h / (best_h + best_f) > params.homography_ratio;
  // Motion recovery from one model, checked by triangulating its inliers.
  auto recover = [&](bool homography) {
    TwoViewResult r = result;
    r.used_homography = homography;
    const std::vector<bool>& inliers = homography ? inliers_h : inliers_f;
    const int n_inliers = static_cast<int>(std::count(inliers.begin(), inliers.end(), true));
    std::vector<Hypothesis> hypotheses;
    if (homography) {
      hypotheses = motions_from_homography(H21, K);
      if (hypotheses.empty()) {
        r.failure = InitFailure::LowParallax;  // a rotation-only homography
        return r;
      }
    } else {
      if (inliers_f.empty()) {
        r.failure = InitFailure::TooFewMatches;
        return r;
      }
      hypotheses = motions_from_essential(K.transpose() * F21 * K);
    }
    std::vector<CheckResult> checks;
    int best = -1, best_good = 0;
    for (size_t i = 0; i < hypotheses.size(); ++i) {
      checks.push_back(check_motion(hypotheses[i], x1, x2, inliers, K, max_error2));
      if (checks.back().good > best_good) {
        best_good = checks.back().good;
        best = static_cast<int>(i);
      }
    }
    const int min_good = std::max(static_cast<int>(0.9 * n_inliers), params.min_triangulated);
    const double similar_ratio = homography ? 0.75 : 0.7;
    int similar = 0;
    for (const auto& c : checks)
      if (c.good > similar_ratio * best_good) ++similar;
    if (best < 0 || best_good < params.min_triangulated) {
      r.failure = InitFailure::TooFewTriangulated;
      return r;
    }
    if (similar > 1) {
      r.rivals.push_back({hypotheses[best].R, hypotheses[best].t});
      for (size_t i = 0; i < checks.size(); ++i)
        if (static_cast<int>(i) != best && checks[i].good > similar_ratio * best_good)
          r.rivals.push_back({hypotheses[i].R, hypotheses[i].t});
    }
    const CheckResult& chosen = checks[best];
    r.parallax_deg = chosen.parallax_deg;
    if (chosen.parallax_deg < params.min_parallax_deg) {
      r.failure = InitFailure::LowParallax;
      return r;
    }
    auto motion = [&](size_t i) {
      TwoViewMotion m;
      m.R21 = hypotheses[i].R;
      m.t21 = hypotheses[i].t;
      m.points = checks[i].points;
      m.triangulated = checks[i].good_mask;
      m.triangulated_count = checks[i].good;
      m.parallax_deg = checks[i].parallax_deg;
      return m;
    };
    if (similar > 1) {
      r.failure = InitFailure::Ambiguous;
      // Kept for a third view to decide (a plane seen from two views has two
      // motions that explain it exactly): every motion that passes the
      // checks on its own, best first.
      if (best_good >= min_good) {
        r.ambiguous_motions.push_back(motion(best));
        for (size_t i = 0; i < checks.size(); ++i)
          if (static_cast<int>(i) != best && checks[i].good > similar_ratio * best_good)
            r.ambiguous_motions.push_back(motion(i));
      }
      return r;
    }
    if (best_good < min_good) {
      r.failure = InitFailure::TooFewTriangulated;
      return r;
    }
    r.ok = true;
    set_motion(r, motion(best));
    return r;
  };
  TwoViewResult primary = recover(use_h);
  if (!primary.ok && primary.failure == InitFailure::Ambiguous && params.try_other_model_when_ambiguous) {
    // A near-planar scene leaves the homography's two-fold ambiguity; the
    // relief that breaks it is what the fundamental matrix sees (and vice versa).
    TwoViewResult other = recover(!use_h);
    if (other.ok) {
      if (params.other_model_must_agree && nearest_rival(primary.rivals, other.t21) > 0) {
        // It sides with a rival: the images do not yet decide; wait for relief or a turn.
        primary.other_model_refused = true;
        return primary;
      }
      other.rivals = std::move(primary.rivals);
      return other;
    }
  }
  return primary;
}

int nearest_rival(const std::vector<RivalMotion>& rivals, const Eigen::Vector3d& t21) {
  int nearest = -1;
  double nearest_cos = -2;
  const Eigen::Vector3d t = t21.normalized();
  for (size_t i = 0; i < rivals.size(); ++i) {
    const double c = rivals[i].t21.normalized().dot(t);
    if (c > nearest_cos) {
      nearest_cos = c;
      nearest = static_cast<int>(i);
    }
  }
  return nearest;
}

namespace {

// Inliers of the third view posed by PnP on the motion's points, -1 when it
// sees too few of them or PnP fails (no evidence either way). The motion
// that is the scene's own fits it; the twin of a plane seen from two views
// is a different plane, which no rigid pose maps onto the third image.
int third_view_support(const TwoViewMotion& motion, const std::vector<Eigen::Vector2d>& x3,
                       const std::vector<double>& inv_sigma2, const Eigen::Matrix3d& K, int* seen) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  std::vector<double> weight;
  for (size_t i = 0; i < motion.points.size() && i < x3.size(); ++i) {
    if (!motion.triangulated[i] || !(inv_sigma2[i] > 0)) continue;
    object.emplace_back(motion.points[i].x(), motion.points[i].y(), motion.points[i].z());
    image.emplace_back(x3[i].x(), x3[i].y());
    weight.push_back(inv_sigma2[i]);
  }
  *seen = static_cast<int>(object.size());
  if (object.size() < 20) return -1;
  cv::Mat Kcv;
  cv::eigen2cv(K, Kcv);
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(object, image, Kcv, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_SQPNP)) return -1;
    cv::solvePnPRefineLM(object, image, Kcv, cv::noArray(), rvec, tvec);
  } catch (const cv::Exception&) {
    return -1;  // a degenerate point set
  }
  cv::Mat Rcv;
  cv::Rodrigues(rvec, Rcv);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(Rcv, R);
  cv::cv2eigen(tvec, t);
  int inliers = 0;
  for (size_t i = 0; i < object.size(); ++i) {
    const Eigen::Vector3d Xc = R * Eigen::Vector3d(object[i].x, object[i].y, object[i].z) + t;
    if (Xc.z() <= 0) continue;
    const Eigen::Vector2d px = (K * Xc).hnormalized();
    if ((px - Eigen::Vector2d(image[i].x, image[i].y)).squaredNorm() * weight[i] < 5.991) ++inliers;
  }
  return inliers;
}

}  // namespace

ThirdViewChoice choose_by_third_view(const TwoViewResult& result, const std::vector<Eigen::Vector2d>& x3,
                                     const std::vector<double>& inv_sigma2, const Eigen::Matrix3d& K,
                                     const TwoViewParams& params) {
  ThirdViewChoice choice;
  if (result.ambiguous_motions.size() < 2 || x3.size() != inv_sigma2.size()) return choice;
  // Shares of each motion's points seen by the third view that fit it: the
  // twin triangulates fewer points, so raw counts would favour the best.
  double* share = choice.share;
  for (int m = 0; m < 2; ++m) {
    int seen = 0;
    choice.support[m] = third_view_support(result.ambiguous_motions[m], x3, inv_sigma2, K, &seen);
    if (choice.support[m] < 0) return choice;  // one candidate cannot be judged: no choice
    share[m] = static_cast<double>(choice.support[m]) / seen;
  }
  const int pick = share[0] >= share[1] ? 0 : 1;
  if (choice.support[pick] >= params.min_triangulated && share[1 - pick] < kThirdViewRatio * share[pick] &&
      result.ambiguous_motions[pick].parallax_deg >= params.min_parallax_deg)
    choice.motion = pick;
  return choice;
}

}  // namespace aie::slam
