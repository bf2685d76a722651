#include "aie/slam/optimize/bundle_adjustment.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <deque>
#include <map>

#include "aie/slam/data/keyframe.hpp"
#include "aie/slam/data/map.hpp"

namespace aie::slam {

void pose_to_params(const Eigen::Isometry3d& T, double* params) {
  const Eigen::Matrix3d R = T.rotation();
  ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(R.data()), params);
  params[3] = T.translation().x();
  params[4] = T.translation().y();
  params[5] = T.translation().z();
}

Eigen::Isometry3d params_to_pose(const double* params) {
  Eigen::Matrix3d R;
  ceres::AngleAxisToRotationMatrix(params, ceres::ColumnMajorAdapter3x3(R.data()));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(params[3], params[4], params[5]);
  return T;
}

namespace {

// Poses are updated on the left, T <- exp(delta) T with delta = (rotation,
// translation), and the cost functions below give their Jacobians with respect
// to delta directly. Ceres only uses the product of the cost Jacobian and
// PlusJacobian, so PlusJacobian is the identity here.
class LeftPoseManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 6; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    double R[9], dR[9];
    ceres::AngleAxisToRotationMatrix(x, ceres::ColumnMajorAdapter3x3(R));
    ceres::AngleAxisToRotationMatrix(delta, ceres::ColumnMajorAdapter3x3(dR));
    const Eigen::Map<const Eigen::Matrix3d> Rm(R), dRm(dR);
    const Eigen::Matrix3d Rn = dRm * Rm;
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(Rn.data()), x_plus_delta);
    const Eigen::Vector3d t = dRm * Eigen::Vector3d(x[3], x[4], x[5]) + Eigen::Vector3d(delta[3], delta[4], delta[5]);
    x_plus_delta[3] = t.x();
    x_plus_delta[4] = t.y();
    x_plus_delta[5] = t.z();
    return true;
  }
  bool PlusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(jacobian).setIdentity();
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    double Ry[9], Rx[9];
    ceres::AngleAxisToRotationMatrix(y, ceres::ColumnMajorAdapter3x3(Ry));
    ceres::AngleAxisToRotationMatrix(x, ceres::ColumnMajorAdapter3x3(Rx));
    const Eigen::Matrix3d dR = Eigen::Map<const Eigen::Matrix3d>(Ry) * Eigen::Map<const Eigen::Matrix3d>(Rx).transpose();
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(dR.data()), y_minus_x);
    const Eigen::Vector3d t = Eigen::Vector3d(y[3], y[4], y[5]) - dR * Eigen::Vector3d(x[3], x[4], x[5]);
    y_minus_x[3] = t.x();
    y_minus_x[4] = t.y();
    y_minus_x[5] = t.z();
    return true;
  }
  bool MinusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(jacobian).setIdentity();
    return true;
  }
};

// Reprojection residual (whitened by the level's sigma) and its Jacobians:
// d/d(delta) of the pose on the left and d/dX of the point. Returns false for
// a point behind the camera (Ceres then rejects the step).
inline bool reprojection(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const double* point, double u, double v,
                         double fx, double fy, double cx, double cy, double sqrt_info, double* residual, double* J_pose,
                         double* J_point) {
  const Eigen::Vector3d p = R * Eigen::Vector3d(point[0], point[1], point[2]) + t;
  if (p.z() < 1e-6) return false;
  const double iz = 1.0 / p.z();
  residual[0] = sqrt_info * (fx * p.x() * iz + cx - u);
  residual[1] = sqrt_info * (fy * p.y() * iz + cy - v);
  if (!J_pose && !J_point) return true;
  Eigen::Matrix<double, 2, 3> Jp;
  Jp << sqrt_info * fx * iz, 0, -sqrt_info * fx * p.x() * iz * iz, 0, sqrt_info * fy * iz, -sqrt_info * fy * p.y() * iz * iz;
  if (J_pose) {
    Eigen::Matrix3d skew;
    skew << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> J(J_pose);
    J.leftCols<3>() = -Jp * skew;
    J.rightCols<3>() = Jp;
  }
  if (J_point) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(J_point);
    J = Jp * R;
  }
  return true;
}

// The same with the pose as angle-axis + translation parameters.
inline bool reprojection(const double* pose, const double* point, double u, double v, double fx, double fy, double cx,
                         double cy, double sqrt_info, double* residual, double* J_pose, double* J_point) {
  Eigen::Matrix3d R;
  ceres::AngleAxisToRotationMatrix(pose, ceres::ColumnMajorAdapter3x3(R.data()));
  return reprojection(R, Eigen::Vector3d(pose[3], pose[4], pose[5]), point, u, v, fx, fy, cx, cy, sqrt_info, residual,
                      J_pose, J_point);
}

class AnalyticReprojectionCost : public ceres::SizedCostFunction<2, 6, 3> {
 public:
  AnalyticReprojectionCost(double u, double v, double fx, double fy, double cx, double cy, double sqrt_info)
      : u_(u), v_(v), fx_(fx), fy_(fy), cx_(cx), cy_(cy), sqrt_info_(sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    return reprojection(parameters[0], parameters[1], u_, v_, fx_, fy_, cx_, cy_, sqrt_info_, residuals,
                        jacobians ? jacobians[0] : nullptr, jacobians ? jacobians[1] : nullptr);
  }

 private:
  double u_, v_, fx_, fy_, cx_, cy_, sqrt_info_;
};

// An observation by a keyframe that the BA holds fixed: the pose is folded in,
// so the residual has no pose block (Ceres would drop it from the reduced
// problem anyway) and no rotation is rebuilt from angle-axis per evaluation.
class AnalyticFixedPoseCost : public ceres::SizedCostFunction<2, 3> {
 public:
  AnalyticFixedPoseCost(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double u, double v, double fx, double fy,
                        double cx, double cy, double sqrt_info)
      : R_(R), t_(t), u_(u), v_(v), fx_(fx), fy_(fy), cx_(cx), cy_(cy), sqrt_info_(sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    return reprojection(R_, t_, parameters[0], u_, v_, fx_, fy_, cx_, cy_, sqrt_info_, residuals, nullptr,
                        jacobians ? jacobians[0] : nullptr);
  }

 private:
  Eigen::Matrix3d R_;
  Eigen::Vector3d t_;
  double u_, v_, fx_, fy_, cx_, cy_, sqrt_info_;
};

class AnalyticPoseOnlyCost : public ceres::SizedCostFunction<2, 6> {
 public:
  AnalyticPoseOnlyCost(const Eigen::Vector3d& X, double u, double v, double fx, double fy, double cx, double cy,
                       double sqrt_info)
      : X_(X), u_(u), v_(v), fx_(fx), fy_(fy), cx_(cx), cy_(cy), sqrt_info_(sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    return reprojection(parameters[0], X_.data(), u_, v_, fx_, fy_, cx_, cy_, sqrt_info_, residuals,
                        jacobians ? jacobians[0] : nullptr, nullptr);
  }

 private:
  Eigen::Vector3d X_;
  double u_, v_, fx_, fy_, cx_, cy_, sqrt_info_;
};

double chi2_of(const double* pose, const double* point, double u, double v, double fx, double fy, double cx, double cy,
               double sqrt_info, bool* behind) {
  double p[3];
  ceres::AngleAxisRotatePoint(pose, point, p);
  p[0] += pose[3];
  p[1] += pose[4];
  p[2] += pose[5];
  *behind = p[2] <= 1e-6;
  if (*behind) return 1e30;
  const double ex = sqrt_info * (fx * p[0] / p[2] + cx - u), ey = sqrt_info * (fy * p[1] / p[2] + cy - v);
  return ex * ex + ey * ey;
}

ceres::Solver::Options solver_options(int iterations, ceres::LinearSolverType type) {
  ceres::Solver::Options options;
  options.linear_solver_type = type;
  options.max_num_iterations = iterations;
  options.num_threads = 1;  // deterministic, and the machine is shared
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  return options;
}

// Stops a solve between iterations when the flag goes up (the step reached so
// far is kept: SOLVER_TERMINATE_SUCCESSFULLY updates the parameter blocks).
class AbortCallback : public ceres::IterationCallback {
 public:
  explicit AbortCallback(const std::atomic<bool>* flag) : flag_(flag) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    if (flag_ && flag_->load(std::memory_order_relaxed)) {
      aborted_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool aborted() const { return aborted_ || (flag_ && flag_->load(std::memory_order_relaxed)); }

 private:
  const std::atomic<bool>* flag_;
  bool aborted_ = false;
};

}  // namespace

int optimize_pose(Frame& frame) {
  const CameraGeometry& cam = *frame.camera;
  const ScalePyramid& pyr = *frame.pyramid;
  const Features& f = *frame.features;
  struct Obs {
    int index;
    Eigen::Vector3d X;
  };
  std::vector<Obs> obs;
  for (size_t i = 0; i < frame.map_points.size(); ++i) {
    const auto& mp = frame.map_points[i];
    if (!mp || mp->bad) {
      frame.map_points[i].reset();
      continue;
    }
    frame.outlier[i] = false;
    obs.push_back({static_cast<int>(i), mp->position});
  }
  if (obs.size() < 3) return 0;
  double pose[6];
  pose_to_params(frame.T_cw, pose);
  ceres::HuberLoss huber(std::sqrt(kChi2Mono));
  LeftPoseManifold manifold;
  constexpr int kRounds = 4;
  for (int round = 0; round < kRounds; ++round) {
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    int used = 0;
    for (const Obs& o : obs) {
      if (frame.outlier[o.index]) continue;
      bool behind = false;
      const double level_info = std::sqrt(pyr.inv_sigma2[f.keypoints[o.index].octave]);
      chi2_of(pose, o.X.data(), f.undistorted[o.index].x(), f.undistorted[o.index].y(), cam.fx, cam.fy, cam.cx, cam.cy,
              level_info, &behind);
      if (behind) continue;
      auto* cost = new AnalyticPoseOnlyCost(o.X, f.undistorted[o.index].x(), f.undistorted[o.index].y(), cam.fx, cam.fy,
                                            cam.cx, cam.cy, level_info);
      problem.AddResidualBlock(cost, round < kRounds - 1 ? &huber : nullptr, pose);
      ++used;
    }
    if (used < 3) break;
    problem.SetManifold(pose, &manifold);
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options(10, ceres::DENSE_QR), &problem, &summary);
    // Re-classify every observation, so earlier outliers can come back.
    for (const Obs& o : obs) {
      bool behind = false;
      const double level_info = std::sqrt(pyr.inv_sigma2[f.keypoints[o.index].octave]);
      const double chi2 = chi2_of(pose, o.X.data(), f.undistorted[o.index].x(), f.undistorted[o.index].y(), cam.fx, cam.fy,
                                  cam.cx, cam.cy, level_info, &behind);
      frame.outlier[o.index] = behind || chi2 > kChi2Mono;
    }
  }
  const Eigen::Isometry3d T = params_to_pose(pose);
  if (T.matrix().allFinite()) frame.T_cw = T;
  int inliers = 0;
  for (const Obs& o : obs)
    if (!frame.outlier[o.index]) ++inliers;
  return inliers;
}

void BundleAdjuster::collect_local(const Map& map, KeyFrame& keyframe, uint64_t mark, int window) {
  std::vector<KeyFrame*> local = {&keyframe};
  for (KeyFrame* kf : keyframe.best_covisibles(window)) local.push_back(kf);
  collect_keyframes(map, local, mark);
}

void BundleAdjuster::collect_keyframes(const Map& map, const std::vector<KeyFrame*>& local, uint64_t mark) {
  held_keyframes_.clear();
  held_points_.clear();
  poses_.clear();
  points_.clear();
  observations_.clear();
  if (local.empty()) return;
  fx_ = local.front()->camera->fx;
  fy_ = local.front()->camera->fy;
  cx_ = local.front()->camera->cx;
  cy_ = local.front()->camera->cy;
  for (KeyFrame* kf : local) kf->marked_for_local_ba = mark;
  std::map<uint64_t, int> point_index;
  for (KeyFrame* kf : local) {
    poses_.push_back({kf->shared_from_this(), {}, kf->id == map.origin_keyframe_id});
    pose_to_params(kf->T_cw, poses_.back().params);
    for (const auto& mp : kf->map_points) {
      if (!mp || mp->bad || point_index.count(mp->id)) continue;
      point_index[mp->id] = static_cast<int>(points_.size());
      points_.push_back({mp, {mp->position.x(), mp->position.y(), mp->position.z()}});
    }
  }
  // Keyframes outside the window that see local points hold the gauge.
  std::map<uint64_t, KeyFrame*> fixed;
  for (const auto& pb : points_)
    for (const auto& [kid, obs] : pb.point->observations)
      if (obs.first->marked_for_local_ba != mark && !obs.first->bad) fixed[kid] = obs.first;
  for (const auto& [kid, kf] : fixed) {
    poses_.push_back({kf->shared_from_this(), {}, true});
    pose_to_params(kf->T_cw, poses_.back().params);
  }
  for (size_t pi = 0; pi < poses_.size(); ++pi) {
    const KeyFrame& kf = *poses_[pi].keyframe;
    const Features& f = *kf.features;
    for (size_t k = 0; k < kf.map_points.size(); ++k) {
      const auto& mp = kf.map_points[k];
      if (!mp || mp->bad) continue;
      auto it = point_index.find(mp->id);
      if (it == point_index.end()) continue;
      observations_.push_back({static_cast<int>(pi), it->second, static_cast<int>(k), f.undistorted[k].x(),
                               f.undistorted[k].y(), std::sqrt(kf.pyramid->inv_sigma2[f.keypoints[k].octave])});
    }
  }
  (void)map;
}

void BundleAdjuster::collect_global(const Map& map) {
  held_keyframes_.clear();
  held_points_.clear();
  poses_.clear();
  points_.clear();
  observations_.clear();
  std::map<uint64_t, int> point_index;
  for (const auto& [kid, kf] : map.keyframes()) {
    if (kf->bad) continue;
    fx_ = kf->camera->fx;
    fy_ = kf->camera->fy;
    cx_ = kf->camera->cx;
    cy_ = kf->camera->cy;
    poses_.push_back({kf, {}, kid == map.origin_keyframe_id});
    pose_to_params(kf->T_cw, poses_.back().params);
  }
  for (const auto& [pid, mp] : map.points()) {
    if (mp->bad) continue;
    point_index[pid] = static_cast<int>(points_.size());
    points_.push_back({mp, {mp->position.x(), mp->position.y(), mp->position.z()}});
  }
  for (size_t pi = 0; pi < poses_.size(); ++pi) {
    const KeyFrame& kf = *poses_[pi].keyframe;
    const Features& f = *kf.features;
    for (size_t k = 0; k < kf.map_points.size(); ++k) {
      const auto& mp = kf.map_points[k];
      if (!mp || mp->bad) continue;
      auto it = point_index.find(mp->id);
      if (it == point_index.end()) continue;
      observations_.push_back({static_cast<int>(pi), it->second, static_cast<int>(k), f.undistorted[k].x(),
                               f.undistorted[k].y(), std::sqrt(kf.pyramid->inv_sigma2[f.keypoints[k].octave])});
    }
  }
}

bool BundleAdjuster::solve(int first_iterations, int second_iterations, const std::atomic<bool>* abort) {
  if (observations_.empty()) return true;
  AbortCallback callback(abort);
  LeftPoseManifold manifold;
  ceres::HuberLoss huber(std::sqrt(kChi2Mono));
  auto classify = [&]() {
    for (Observation& o : observations_) {
      bool behind = false;
      const double chi2 = chi2_of(poses_[o.pose].params, points_[o.point].params, o.u, o.v, fx_, fy_, cx_, cy_, o.sqrt_info,
                                  &behind);
      o.outlier = behind || chi2 > kChi2Mono;
    }
  };
  // Fixed poses do not move: their rotations are built once, not per evaluation.
  std::vector<Eigen::Isometry3d> fixed_pose(poses_.size(), Eigen::Isometry3d::Identity());
  for (size_t i = 0; i < poses_.size(); ++i)
    if (poses_[i].fixed) fixed_pose[i] = params_to_pose(poses_[i].params);
  auto run = [&](int iterations, bool robust, bool skip_outliers) {
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    // The cost functions live here in blocks, not one heap object per
    // residual; a deque never moves them, so the pointers Ceres keeps stay
    // valid, and it outlives the problem.
    std::deque<AnalyticReprojectionCost> free_costs;
    std::deque<AnalyticFixedPoseCost> fixed_costs;
    ceres::Problem problem(problem_options);
    std::vector<bool> pose_used(poses_.size(), false), point_used(points_.size(), false);
    int residuals = 0;
    for (const Observation& o : observations_) {
      if (skip_outliers && o.outlier) continue;
      bool behind = false;
      PoseBlock& pose = poses_[o.pose];
      chi2_of(pose.params, points_[o.point].params, o.u, o.v, fx_, fy_, cx_, cy_, o.sqrt_info, &behind);
      if (behind) continue;  // Ceres needs a valid residual at the start
      if (pose.fixed) {
        fixed_costs.emplace_back(fixed_pose[o.pose].linear(), fixed_pose[o.pose].translation(), o.u, o.v, fx_, fy_,
                                 cx_, cy_, o.sqrt_info);
        problem.AddResidualBlock(&fixed_costs.back(), robust ? &huber : nullptr, points_[o.point].params);
      } else {
        free_costs.emplace_back(o.u, o.v, fx_, fy_, cx_, cy_, o.sqrt_info);
        problem.AddResidualBlock(&free_costs.back(), robust ? &huber : nullptr, pose.params, points_[o.point].params);
        pose_used[o.pose] = true;
      }
      point_used[o.point] = true;
      ++residuals;
    }
    if (residuals == 0) return;
    for (size_t i = 0; i < poses_.size(); ++i)
      if (pose_used[i]) problem.SetManifold(poses_[i].params, &manifold);
    ceres::Solver::Summary summary;
    // Few cameras: the reduced camera system is small and dense.
    const auto solver = poses_.size() <= 80 ? ceres::DENSE_SCHUR : ceres::SPARSE_SCHUR;
    ceres::Solver::Options options = solver_options(iterations, solver);
    if (abort) options.callbacks.push_back(&callback);
    // Points first, cameras second: the Schur ordering we know, instead of
    // Ceres searching for an independent set on every solve (~40% of its
    // preprocessing, ~10% of a local BA).
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (size_t i = 0; i < points_.size(); ++i)
      if (point_used[i]) ordering->AddElementToGroup(points_[i].params, 0);
    for (size_t i = 0; i < poses_.size(); ++i)
      if (pose_used[i]) ordering->AddElementToGroup(poses_[i].params, 1);
    options.linear_solver_ordering = ordering;
    ceres::Solve(options, &problem, &summary);
  };
  if (callback.aborted()) return false;
  run(first_iterations, true, false);
  classify();
  if (callback.aborted()) return false;
  if (second_iterations > 0) {
    run(second_iterations, false, true);
    classify();
  }
  return !callback.aborted();
}

bool BundleAdjuster::holds(const KeyFrame* keyframe) const {
  if (held_keyframes_.empty())
    for (const PoseBlock& pb : poses_) held_keyframes_.insert(pb.keyframe.get());
  return held_keyframes_.count(keyframe) > 0;
}

bool BundleAdjuster::holds(const MapPoint* point) const {
  if (held_points_.empty())
    for (const PointBlock& pb : points_) held_points_.insert(pb.point.get());
  return held_points_.count(point) > 0;
}

int BundleAdjuster::apply(Map& map) {
  for (const PoseBlock& pb : poses_) {
    if (pb.fixed || pb.keyframe->bad) continue;
    const Eigen::Isometry3d T = params_to_pose(pb.params);
    if (T.matrix().allFinite()) pb.keyframe->T_cw = T;
  }
  for (const PointBlock& pb : points_) {
    if (pb.point->bad) continue;
    const Eigen::Vector3d X(pb.params[0], pb.params[1], pb.params[2]);
    if (X.allFinite()) pb.point->position = X;
  }
  int erased = 0;
  for (const Observation& o : observations_) {
    if (!o.outlier) continue;
    KeyFrame* kf = poses_[o.pose].keyframe.get();
    if (kf->bad) continue;
    if (kf->map_points[o.keypoint] == points_[o.point].point) {
      map.erase_observation(kf, o.keypoint);
      ++erased;
    }
  }
  for (const PointBlock& pb : points_)
    if (!pb.point->bad) pb.point->update_normal_and_depth();
  return erased;
}

}  // namespace aie::slam
