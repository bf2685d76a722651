#include "aie/eval/evaluate.hpp"

#include "aie/host/json.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace aie::eval {

namespace {

// Index of the pose in `tr` nearest in time to `ts`, or -1 if none within max_dt.
long nearest(const Trajectory& tr, double ts, double max_dt) {
  const StampedPose* p = pose_near(tr, ts, max_dt);
  return p ? static_cast<long>(p - tr.poses.data()) : -1;
}

double rotation_angle_deg(const Eigen::Matrix3d& R) {
  // Via the quaternion: accurate for tiny angles, unlike acos((tr R - 1) / 2).
  const Eigen::Quaterniond q(R);
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * 180.0 / 3.141592653589793;
}

void json_stats(std::ostream& o, const std::string& prefix, const std::string& suffix, const ErrorStats& s) {
  o << "\"" << prefix << "rms" << suffix << "\": " << s.rms << ", \"" << prefix << "mean" << suffix
    << "\": " << s.mean << ", \"" << prefix << "median" << suffix << "\": " << s.median << ", \"" << prefix
    << "std" << suffix << "\": " << s.std << ", \"" << prefix << "min" << suffix << "\": " << s.min << ", \""
    << prefix << "max" << suffix << "\": " << s.max << ", ";
}

// Sim(3) scale that maps est[first, last) onto gt[first, last) (Umeyama), NaN
// when the window is too short or does not move.
double window_scale(const Eigen::Matrix3Xd& est, const Eigen::Matrix3Xd& gt, long first, long last) {
  const long n = last - first;
  if (n < 3) return std::nan("");
  const Eigen::Matrix3Xd a = est.middleCols(first, n), b = gt.middleCols(first, n);
  const Eigen::Vector3d ca = a.rowwise().mean(), cb = b.rowwise().mean();
  if ((a.colwise() - ca).squaredNorm() <= 0 || (b.colwise() - cb).squaredNorm() <= 0) return std::nan("");
  const Eigen::Matrix4d S = Eigen::umeyama(a, b, true);
  const double s = std::cbrt(S.block<3, 3>(0, 0).determinant());
  return s > 0 && std::isfinite(s) ? s : std::nan("");
}

}  // namespace

Alignment parse_alignment(const std::string& n) {
  if (n == "none") return Alignment::none;
  if (n == "se3") return Alignment::se3;
  if (n == "sim3") return Alignment::sim3;
  throw std::invalid_argument("unknown alignment '" + n + "' (known: sim3, se3, none)");
}

const char* alignment_name(Alignment a) {
  switch (a) {
    case Alignment::none: return "none";
    case Alignment::se3: return "se3";
    case Alignment::sim3: return "sim3";
  }
  return "none";
}

DeltaUnit parse_delta_unit(const std::string& n) {
  if (n == "frames" || n == "f") return DeltaUnit::frames;
  if (n == "meters" || n == "m") return DeltaUnit::meters;
  if (n == "seconds" || n == "s") return DeltaUnit::seconds;
  throw std::invalid_argument("unknown RPE delta unit '" + n + "' (known: frames, m, s)");
}

ErrorStats error_stats(std::vector<double> v) {
  ErrorStats s;
  s.count = v.size();
  if (v.empty()) return s;
  const double n = static_cast<double>(v.size());
  double sum = 0, sq = 0;
  for (double x : v) {
    sum += x;
    sq += x * x;
  }
  s.mean = sum / n;
  s.rms = std::sqrt(sq / n);
  s.std = std::sqrt(std::max(0.0, sq / n - s.mean * s.mean));  // population std, as numpy / evo
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  const size_t m = v.size() / 2;
  s.median = v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
  return s;
}

EvalResult evaluate(const Trajectory& est, const Trajectory& gt, const EvalOptions& o) {
  if (!(o.max_dt >= 0)) throw std::invalid_argument("evaluate: max_dt must be >= 0");
  if (!(o.rpe_delta > 0)) throw std::invalid_argument("evaluate: the RPE delta must be > 0");
  if (est.empty()) throw std::invalid_argument("evaluate: the estimate has no poses");
  if (gt.empty()) throw std::invalid_argument("evaluate: the ground truth has no poses");
  EvalResult r;
  r.options = o;
  r.estimate_poses = est.size();
  r.groundtruth_poses = gt.size();

  // Association as evo: each pose of the shorter trajectory takes the nearest
  // pose in time of the longer one, if within max_dt.
  std::vector<std::pair<size_t, size_t>> pairs;  // (estimate index, ground-truth index)
  const bool est_shorter = est.size() <= gt.size();
  const Trajectory& shorter = est_shorter ? est : gt;
  const Trajectory& longer = est_shorter ? gt : est;
  for (size_t i = 0; i < shorter.size(); ++i) {
    const long j = nearest(longer, shorter.poses[i].timestamp, o.max_dt);
    if (j < 0) continue;
    pairs.emplace_back(est_shorter ? i : static_cast<size_t>(j), est_shorter ? static_cast<size_t>(j) : i);
  }
  r.matched = pairs.size();
  if (pairs.size() < 3)
    throw std::invalid_argument("evaluate: only " + std::to_string(pairs.size()) +
                                " poses match in time (max_dt " + std::to_string(o.max_dt) +
                                " s); check the timestamps of both trajectories");

  const size_t n = pairs.size();
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (size_t k = 0; k < n; ++k) {
    src.col(static_cast<long>(k)) = est.poses[pairs[k].first].t;
    dst.col(static_cast<long>(k)) = gt.poses[pairs[k].second].t;
  }
  Eigen::Matrix4d S = Eigen::Matrix4d::Identity();
  if (o.align != Alignment::none) S = Eigen::umeyama(src, dst, o.align == Alignment::sim3);
  const Eigen::Matrix3d sR = S.block<3, 3>(0, 0);
  const double scale = std::cbrt(sR.determinant());
  if (!(scale > 0) || !std::isfinite(scale))
    throw std::invalid_argument("evaluate: degenerate alignment (the estimate does not move?)");
  const Eigen::Matrix3d R = sR / scale;
  const Eigen::Vector3d t = S.block<3, 1>(0, 3);
  r.alignment = S;
  r.scale = scale;
  {
    const long third = static_cast<long>(n / 3);
    const double s_first = window_scale(src, dst, 0, third);
    const double s_last = window_scale(src, dst, static_cast<long>(n) - third, static_cast<long>(n));
    r.scale_drift = s_first / s_last;  // the estimate's size is 1 / its scale
  }

  // ATE (translation part), evo's APE.
  std::vector<Eigen::Isometry3d> P(n), Q(n);  // aligned estimate, ground truth
  for (size_t k = 0; k < n; ++k) {
    const StampedPose& e = est.poses[pairs[k].first];
    const StampedPose& g = gt.poses[pairs[k].second];
    P[k].setIdentity();
    P[k].linear() = R * e.q.toRotationMatrix();
    P[k].translation() = sR * e.t + t;
    Q[k] = g.matrix();
    r.times.push_back(g.timestamp);
    r.gt_positions.push_back(g.t);
    r.est_positions.push_back(P[k].translation());
    r.ate_errors.push_back((P[k].translation() - g.t).norm());
  }
  r.ate = error_stats(r.ate_errors);

  // RPE: consecutive pairs of ids spaced by the delta (frames, path metres on
  // the ground truth, or seconds), E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j).
  std::vector<size_t> ids;
  if (o.rpe_unit == DeltaUnit::frames) {
    const size_t step = std::max<size_t>(1, static_cast<size_t>(std::lround(o.rpe_delta)));
    for (size_t k = 0; k < n; k += step) ids.push_back(k);
  } else {
    double accumulated = 0;
    for (size_t k = 1; k < n; ++k) {
      accumulated += o.rpe_unit == DeltaUnit::meters ? (P[k].translation() - P[k - 1].translation()).norm()
                                                      : r.times[k] - r.times[k - 1];
      if (accumulated >= o.rpe_delta) {
        ids.push_back(k);
        accumulated = 0;
      }
    }
  }
  // No pair means no RPE: 0 would read as a perfect one.
  if (ids.size() < 2) {
    double span = static_cast<double>(n - 1);
    const char* unit = " frames";
    if (o.rpe_unit == DeltaUnit::meters) {
      span = 0;
      for (size_t k = 1; k < n; ++k) span += (P[k].translation() - P[k - 1].translation()).norm();
      unit = " m";
    } else if (o.rpe_unit == DeltaUnit::seconds) {
      span = r.times[n - 1] - r.times[0];
      unit = " s";
    }
    std::ostringstream msg;
    msg << "evaluate: no pose pair for the RPE: its delta " << o.rpe_delta << unit << " is longer than the " << span
        << unit << " the " << n << " matched poses span; give a smaller delta (--rpe-delta)";
    throw std::invalid_argument(msg.str());
  }
  std::vector<double> rpe_t, rpe_r;
  for (size_t k = 0; k + 1 < ids.size(); ++k) {
    const size_t i = ids[k], j = ids[k + 1];
    const Eigen::Isometry3d E = (Q[i].inverse() * Q[j]).inverse() * (P[i].inverse() * P[j]);
    rpe_t.push_back(E.translation().norm());
    rpe_r.push_back(rotation_angle_deg(E.linear()));
  }
  r.rpe_trans = error_stats(rpe_t);
  r.rpe_rot = error_stats(rpe_r);

  // Coverage of the ground truth's time span: the time between consecutive
  // matched estimate poses counts unless the gap is a tracking loss (longer
  // than coverage_gap, by default 5x the median estimate period).
  std::vector<double> gaps;
  for (size_t k = 1; k < n; ++k) gaps.push_back(r.times[k] - r.times[k - 1]);
  double gap_limit = o.coverage_gap;
  if (gap_limit <= 0) {
    std::vector<double> sorted = gaps;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    gap_limit = std::max(5.0 * sorted[sorted.size() / 2], 2.0 * o.max_dt);
  }
  r.coverage_gap = gap_limit;
  const double span = gt.poses.back().timestamp - gt.poses.front().timestamp;
  double covered = 0;
  for (double g : gaps)
    if (g <= gap_limit) covered += g;
  r.coverage = span > 0 ? std::min(1.0, covered / span) : 1.0;
  return r;
}

WindowedError windowed_ate(const Trajectory& est, const Trajectory& gt, double window_s, const EvalOptions& o,
                           size_t min_poses) {
  if (!(window_s > 0)) throw std::invalid_argument("windowed_ate: the window must be > 0 s");
  WindowedError w;
  w.window_s = window_s;
  size_t first = 0;
  while (first < est.size()) {
    const double t0 = est.poses[first].timestamp;
    size_t last = first;
    while (last < est.size() && est.poses[last].timestamp < t0 + window_s) ++last;
    Trajectory part;
    part.poses.assign(est.poses.begin() + static_cast<long>(first), est.poses.begin() + static_cast<long>(last));
    first = last;
    if (part.size() < std::max<size_t>(min_poses, 3)) continue;
    try {
      const EvalResult r = evaluate(part, gt, o);
      if (r.matched < min_poses) continue;
      w.starts.push_back(t0);
      w.rms.push_back(r.ate.rms);
    } catch (const std::invalid_argument&) {
      // Too few matches or a window that does not move: no figure for it.
    }
  }
  if (!w.rms.empty()) w.stats = error_stats(w.rms);
  return w;
}

MotionError relative_motion_error(const Trajectory& est, const Trajectory& gt, double t1, double t2, double max_dt) {
  auto pose_at = [&](const Trajectory& tr, double ts, const char* which) {
    const long i = nearest(tr, ts, max_dt);
    if (i < 0) {
      std::ostringstream m;
      m << "relative_motion_error: the " << which << " has no pose within " << max_dt << " s of t = " << ts;
      throw std::invalid_argument(m.str());
    }
    return tr.poses[static_cast<size_t>(i)].matrix();
  };
  const Eigen::Isometry3d E = pose_at(est, t1, "estimate").inverse() * pose_at(est, t2, "estimate");
  const Eigen::Isometry3d G = pose_at(gt, t1, "ground truth").inverse() * pose_at(gt, t2, "ground truth");
  if (!(E.translation().norm() > 0) || !(G.translation().norm() > 0))
    throw std::invalid_argument("relative_motion_error: no translation between the two times");
  MotionError e;
  e.rotation_deg = rotation_angle_deg(G.linear().transpose() * E.linear());
  const double c = E.translation().normalized().dot(G.translation().normalized());
  e.direction_deg = std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / 3.141592653589793;
  return e;
}

std::string to_json(const EvalResult& r) {
  std::ostringstream o;
  o << std::setprecision(10) << "{";
  json_stats(o, "ate_", "", r.ate);
  json_stats(o, "rpe_trans_", "", r.rpe_trans);
  json_stats(o, "rpe_rot_", "_deg", r.rpe_rot);
  const char* unit = r.options.rpe_unit == DeltaUnit::frames ? "frames"
                     : r.options.rpe_unit == DeltaUnit::meters ? "m" : "s";
  o << "\"rpe_pairs\": " << r.rpe_trans.count << ", \"matched\": " << r.matched << ", \"estimate_poses\": "
    << r.estimate_poses << ", \"groundtruth_poses\": " << r.groundtruth_poses << ", \"coverage\": " << r.coverage
    << ", \"coverage_gap\": " << r.coverage_gap << ", \"scale\": " << r.scale
    << ", \"scale_drift\": " << aie::host::json_number(r.scale_drift) << ", \"align\": \"" << alignment_name(r.options.align) << "\", \"max_dt\": "
    << r.options.max_dt << ", \"rpe_delta\": " << r.options.rpe_delta << ", \"rpe_unit\": \"" << unit << "\"}";
  return o.str();
}

void write_errors_csv(const EvalResult& result, const std::string& csv_path) {
  // Written whole to a temporary name, then renamed: a script never reads half a file.
  const std::string temporary = csv_path + ".tmp";
  std::FILE* f = std::fopen(temporary.c_str(), "w");
  if (!f) throw std::runtime_error(csv_path + ": cannot write: " + std::strerror(errno));
  bool ok = std::fprintf(f, "time,gt_x,gt_y,gt_z,est_x,est_y,est_z,ate\n") > 0;
  for (size_t i = 0; ok && i < result.times.size(); ++i) {
    const Eigen::Vector3d& g = result.gt_positions[i];
    const Eigen::Vector3d& e = result.est_positions[i];
    ok = std::fprintf(f, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", result.times[i], g.x(), g.y(), g.z(), e.x(),
                      e.y(), e.z(), result.ate_errors[i]) > 0;
  }
  const int saved = errno;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok || std::rename(temporary.c_str(), csv_path.c_str()) != 0) {
    const int err = ok ? errno : saved;
    std::remove(temporary.c_str());
    throw std::runtime_error(csv_path + ": cannot write: " + std::strerror(err ? err : EIO));
  }
}

}  // namespace aie::eval
