#include "aie/eval/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace aie::eval {

namespace {

std::ifstream open_or_throw(const std::string& path, const char* what) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(std::string(what) + " " + path + ": cannot be opened");
  return f;
}

[[noreturn]] void fail(const std::string& path, int line, const std::string& msg) {
  throw std::runtime_error(path + ":" + std::to_string(line) + ": " + msg);
}

// Splits on whitespace and/or commas; parses every field as a finite number.
bool parse_numbers(const std::string& text, std::vector<double>& out, std::string& bad) {
  out.clear();
  std::string s = text;
  std::replace(s.begin(), s.end(), ',', ' ');
  std::istringstream in(s);
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) {
      bad = token;
      return false;
    }
    out.push_back(v);
  }
  return true;
}

bool is_comment_or_blank(const std::string& line) {
  const size_t p = line.find_first_not_of(" \t\r");
  return p == std::string::npos || line[p] == '#' || line[p] == '%';
}

StampedPose make_pose(const std::string& path, int line_no, double ts, const Eigen::Vector3d& t,
                      Eigen::Quaterniond q) {
  // stableNorm, since a finite quaternion of huge components overflows norm() to inf.
  const double n = q.coeffs().stableNorm();
  if (!(n > 1e-6)) fail(path, line_no, "the quaternion is zero");
  q.coeffs() /= n;
  StampedPose p;
  p.timestamp = ts;
  p.t = t;
  p.q = q;
  return p;
}

void check_order(const std::string& path, const std::vector<int>& lines, const Trajectory& tr) {
  for (size_t i = 1; i < tr.poses.size(); ++i)
    if (tr.poses[i].timestamp < tr.poses[i - 1].timestamp)  // equal happens in TUM fr2 files
      fail(path, lines[i], "timestamp " + std::to_string(tr.poses[i].timestamp) +
                               " is before the previous one");
}

}  // namespace

Eigen::Isometry3d StampedPose::matrix() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = t;
  return T;
}

Trajectory read_tum(const std::string& path) {
  std::ifstream f = open_or_throw(path, "trajectory");
  Trajectory tr;
  std::vector<int> lines;
  std::string line, bad;
  std::vector<double> v;
  for (int no = 1; std::getline(f, line); ++no) {
    if (is_comment_or_blank(line)) continue;
    if (!parse_numbers(line, v, bad)) fail(path, no, "'" + bad + "' is not a number");
    if (v.size() != 8)
      fail(path, no, "expected 8 values (timestamp tx ty tz qx qy qz qw), found " + std::to_string(v.size()));
    tr.poses.push_back(make_pose(path, no, v[0], {v[1], v[2], v[3]}, Eigen::Quaterniond(v[7], v[4], v[5], v[6])));
    lines.push_back(no);
  }
  check_order(path, lines, tr);
  return tr;
}

void write_tum(const Trajectory& tr, std::ostream& f) {
  const auto flags = f.flags();
  const auto precision = f.precision();
  f << "# timestamp tx ty tz qx qy qz qw\n" << std::fixed;
  for (const StampedPose& p : tr.poses) {
    f << std::setprecision(6) << p.timestamp << std::setprecision(9) << ' ' << p.t.x() << ' ' << p.t.y() << ' '
      << p.t.z() << ' ' << p.q.x() << ' ' << p.q.y() << ' ' << p.q.z() << ' ' << p.q.w() << '\n';
  }
  f.flags(flags);
  f.precision(precision);
}

void write_tum(const Trajectory& tr, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("trajectory " + path + ": cannot be written");
  write_tum(tr, f);
  f.close();
  if (!f) throw std::runtime_error("trajectory " + path + ": write failed");
}

Trajectory read_kitti(const std::string& path, const std::string& times_path, double fps) {
  if (!(fps > 0)) throw std::invalid_argument("read_kitti: fps must be > 0");
  std::vector<double> times;
  if (!times_path.empty()) {
    std::ifstream tf = open_or_throw(times_path, "KITTI times");
    std::string line, bad;
    std::vector<double> v;
    for (int no = 1; std::getline(tf, line); ++no) {
      if (is_comment_or_blank(line)) continue;
      if (!parse_numbers(line, v, bad) || v.size() != 1) fail(times_path, no, "expected one timestamp");
      times.push_back(v[0]);
    }
  }
  std::ifstream f = open_or_throw(path, "trajectory");
  Trajectory tr;
  std::vector<int> lines;
  std::string line, bad;
  std::vector<double> v;
  for (int no = 1; std::getline(f, line); ++no) {
    if (is_comment_or_blank(line)) continue;
    if (!parse_numbers(line, v, bad)) fail(path, no, "'" + bad + "' is not a number");
    if (v.size() != 12) fail(path, no, "expected 12 values (3x4 pose, row-major), found " + std::to_string(v.size()));
    Eigen::Matrix3d R;
    R << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    // Re-orthonormalise: KITTI files store rounded matrices.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d Rn = svd.matrixU() * svd.matrixV().transpose();
    if (Rn.determinant() < 0) fail(path, no, "the rotation is a reflection");
    const size_t index = tr.poses.size();
    double ts = index / fps;
    if (!times.empty()) {
      if (index >= times.size()) fail(times_path, static_cast<int>(times.size()), "fewer timestamps than poses in " + path);
      ts = times[index];
    }
    tr.poses.push_back(make_pose(path, no, ts, {v[3], v[7], v[11]}, Eigen::Quaterniond(Rn)));
    lines.push_back(no);
  }
  if (!times.empty() && times.size() != tr.poses.size())
    throw std::runtime_error(times_path + ": " + std::to_string(times.size()) + " timestamps for " +
                             std::to_string(tr.poses.size()) + " poses in " + path);
  check_order(path, lines, tr);
  return tr;
}

Trajectory read_euroc_csv(const std::string& path) {
  std::ifstream f = open_or_throw(path, "trajectory");
  Trajectory tr;
  std::vector<int> lines;
  std::string line, bad;
  std::vector<double> v;
  for (int no = 1; std::getline(f, line); ++no) {
    if (is_comment_or_blank(line)) continue;
    if (!parse_numbers(line, v, bad)) fail(path, no, "'" + bad + "' is not a number");
    if (v.size() < 8) fail(path, no, "expected timestamp_ns, p_x, p_y, p_z, q_w, q_x, q_y, q_z");
    tr.poses.push_back(make_pose(path, no, v[0] * 1e-9, {v[1], v[2], v[3]}, Eigen::Quaterniond(v[4], v[5], v[6], v[7])));
    lines.push_back(no);
  }
  check_order(path, lines, tr);
  return tr;
}

Trajectory read_trajectory(const std::string& path) {
  std::ifstream f = open_or_throw(path, "trajectory");
  std::string line, bad;
  std::vector<double> v;
  for (int no = 1; std::getline(f, line); ++no) {
    if (is_comment_or_blank(line)) continue;
    const bool commas = line.find(',') != std::string::npos;
    if (!parse_numbers(line, v, bad)) fail(path, no, "'" + bad + "' is not a number");
    if (commas && v.size() >= 8) return read_euroc_csv(path);
    if (v.size() == 8) return read_tum(path);
    if (v.size() == 12) return read_kitti(path);
    fail(path, no, "unknown trajectory format: " + std::to_string(v.size()) +
                       " values (TUM has 8, KITTI 12, EuRoC CSV >= 8 comma-separated)");
  }
  throw std::runtime_error("trajectory " + path + ": no poses");
}

const StampedPose* pose_near(const Trajectory& tr, double ts, double max_dt) {
  const auto& p = tr.poses;
  if (!std::isfinite(ts)) return nullptr;
  auto it = std::lower_bound(p.begin(), p.end(), ts, [](const StampedPose& a, double t) { return a.timestamp < t; });
  const StampedPose* best = nullptr;
  double best_dt = max_dt;
  for (auto c : {it, it == p.begin() ? it : it - 1}) {
    if (c == p.end()) continue;
    const double dt = std::abs(c->timestamp - ts);
    if (dt <= best_dt) {
      best_dt = dt;
      best = &*c;
    }
  }
  return best;
}

}  // namespace aie::eval
