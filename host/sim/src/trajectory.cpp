#include "aie/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "random.hpp"

namespace aie::sim {

namespace {

constexpr double kPi = 3.141592653589793;

using Path = std::vector<Eigen::Vector2d>;  // closed polyline, dense

// Chaikin corner cutting on a closed polygon: converges to a smooth
// quadratic B-spline, which rounds the lawnmower's turns.
Path chaikin_closed(Path p, int iterations) {
  for (int it = 0; it < iterations; ++it) {
    Path q;
    q.reserve(p.size() * 2);
    for (size_t i = 0; i < p.size(); ++i) {
      const Eigen::Vector2d& a = p[i];
      const Eigen::Vector2d& b = p[(i + 1) % p.size()];
      q.push_back(0.75 * a + 0.25 * b);
      q.push_back(0.25 * a + 0.75 * b);
    }
    p.swap(q);
  }
  return p;
}

Path make_path(const std::string& shape, const SceneOptions& pool, Rng& rng) {
  const double cx = pool.length / 2, cy = pool.width / 2;
  // Keep a margin from the walls scaled with the pool (0.75 m / 0.55 m for 3x2).
  const double ax = pool.length / 2 - 0.75, ay = pool.width / 2 - 0.55;
  if (ax <= 0.05 || ay <= 0.05) throw std::invalid_argument("trajectory: the pool is too small");
  Path p;
  const int n = 4000;
  if (shape == "loop") {
    // An ellipse with a gentle, seed-dependent wobble of its radius.
    const double w1 = rng.uniform(0, 2 * kPi), w2 = rng.uniform(0, 2 * kPi);
    for (int i = 0; i < n; ++i) {
      const double s = 2 * kPi * i / n;
      const double k = 1.0 + 0.04 * std::sin(2 * s + w1) + 0.03 * std::sin(3 * s + w2);
      p.emplace_back(cx + ax * k * std::cos(s), cy + ay * k * std::sin(s));
    }
  } else if (shape == "figure8") {
    for (int i = 0; i < n; ++i) {
      const double s = 2 * kPi * i / n;
      p.emplace_back(cx + ax * std::sin(s), cy + ay * std::sin(2 * s));
    }
  } else if (shape == "lawnmower") {
    // Four rows along x joined by turns, then a return leg closing the loop.
    const double x0 = cx - ax, x1 = cx + ax, y0 = cy - ay;
    const double dy = 2 * ay / 3;
    Path corners = {{x0, y0},          {x1, y0},          {x1, y0 + dy},     {x0, y0 + dy},
                    {x0, y0 + 2 * dy}, {x1, y0 + 2 * dy}, {x1, y0 + 3 * dy}, {x0 - 0.15, y0 + 3 * dy},
                    {x0 - 0.15, y0}};
    // Densify straight edges before smoothing so the rows stay straight.
    Path dense;
    for (size_t i = 0; i < corners.size(); ++i) {
      const Eigen::Vector2d a = corners[i], b = corners[(i + 1) % corners.size()];
      const int steps = std::max(2, static_cast<int>((b - a).norm() / 0.1));
      for (int k = 0; k < steps; ++k) dense.push_back(a + (b - a) * (static_cast<double>(k) / steps));
    }
    p = chaikin_closed(dense, 6);
  } else {
    throw std::invalid_argument("unknown trajectory '" + shape + "' (known: loop, lawnmower, figure8)");
  }
  return p;
}

// Position on a closed polyline at arc length s (wraps around).
struct ArcLengthPath {
  Path pts;
  std::vector<double> cumulative;  // cumulative[i] = arc length at pts[i]; back() = total
  explicit ArcLengthPath(Path p) : pts(std::move(p)) {
    cumulative.resize(pts.size() + 1, 0.0);
    for (size_t i = 0; i < pts.size(); ++i)
      cumulative[i + 1] = cumulative[i] + (pts[(i + 1) % pts.size()] - pts[i]).norm();
  }
  double total() const { return cumulative.back(); }
  Eigen::Vector2d at(double s) const {
    s = std::fmod(s, total());
    if (s < 0) s += total();
    const size_t i = static_cast<size_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), s) - cumulative.begin() - 1);
    const size_t j = std::min(i, pts.size() - 1);
    const double seg = cumulative[j + 1] - cumulative[j];
    const double f = seg > 0 ? (s - cumulative[j]) / seg : 0.0;
    return pts[j] + f * (pts[(j + 1) % pts.size()] - pts[j]);
  }
};

}  // namespace

std::vector<std::string> trajectory_shapes() { return {"loop", "lawnmower", "figure8"}; }

Eigen::Matrix3d camera_orientation(double heading, double tilt, double roll, double pitch) {
  const Eigen::Vector3d forward(std::cos(heading), std::sin(heading), 0.0);
  const Eigen::Vector3d right(std::sin(heading), -std::cos(heading), 0.0);
  const Eigen::Vector3d down(0, 0, -1);
  const Eigen::Vector3d z = std::cos(tilt) * down + std::sin(tilt) * forward;  // optical axis
  const Eigen::Vector3d x = right;
  const Eigen::Vector3d y = z.cross(x);  // image down
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return R * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()).toRotationMatrix() *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

std::vector<TimedPose> make_trajectory(const TrajectoryOptions& o, const SceneOptions& pool,
                                       std::uint64_t seed) {
  if (o.frames < 1) throw std::invalid_argument("trajectory: frames must be >= 1");
  if (!(o.fps > 0)) throw std::invalid_argument("trajectory: fps must be > 0");
  if (!(o.speed > 0 && o.speed < 2)) throw std::invalid_argument("trajectory: speed must be in (0, 2) m/s");
  if (!(o.altitude > 0.3 && o.altitude < pool.depth - 0.1))
    throw std::invalid_argument("trajectory: altitude must be in (0.3, depth - 0.1) m");
  Rng rng(derive_seed(seed, 11));
  const ArcLengthPath path(make_path(o.shape, pool, rng));
  double phase[6];
  for (double& ph : phase) ph = rng.uniform(0, 2 * kPi);
  const double tilt = o.tilt_deg * kPi / 180.0;
  const double deg = kPi / 180.0;

  // Heading from the chord over +-0.15 m: the vehicle turns smoothly.
  const auto path_heading = [&](double s) {
    const Eigen::Vector2d tangent = path.at(s + 0.15) - path.at(s - 0.15);
    return std::atan2(tangent.y(), tangent.x());
  };
  // Like a pilot, slow down in tight turns to keep the yaw rate near 0.6 rad/s
  // (but never below 60% of the cruise speed).
  const double max_yaw_rate = 0.6;
  const auto speed_at = [&](double s) {
    double turn = path_heading(s + 0.05) - path_heading(s - 0.05);
    turn = std::atan2(std::sin(turn), std::cos(turn));
    const double curvature = std::abs(turn) / 0.1;
    const double v = curvature > 1e-9 ? max_yaw_rate / curvature : o.speed;
    return std::clamp(v, 0.6 * o.speed, o.speed);
  };

  std::vector<TimedPose> poses;
  poses.reserve(static_cast<size_t>(o.frames));
  double s = 0;
  for (int i = 0; i < o.frames; ++i) {
    const double t = i / o.fps;
    const Eigen::Vector2d xy = path.at(s);
    const double heading = path_heading(s) + 5 * deg * std::sin(2 * kPi * t / 6.3 + phase[0]);
    const double z = o.altitude + 0.08 * std::sin(2 * kPi * t / 17.0 + phase[1]) +
                     0.03 * std::sin(2 * kPi * t / 7.3 + phase[2]);
    const double roll = 3 * deg * std::sin(2 * kPi * t / 5.1 + phase[3]);
    const double pitch = 4 * deg * std::sin(2 * kPi * t / 8.7 + phase[4]);
    TimedPose p;
    p.timestamp = o.start_time + t;
    p.T_wc.setIdentity();
    p.T_wc.linear() = camera_orientation(heading, tilt, roll, pitch);
    p.T_wc.translation() = Eigen::Vector3d(xy.x(), xy.y(), z);
    poses.push_back(p);
    // Midpoint step of ds/dt = v(s).
    const double half = s + 0.5 * speed_at(s) / o.fps;
    s += speed_at(half) / o.fps;
  }
  return poses;
}

}  // namespace aie::sim
