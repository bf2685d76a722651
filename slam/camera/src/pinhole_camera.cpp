#include "aie/camera/pinhole_camera.hpp"

#include "yaml_keys.hpp"

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace aie::camera {

namespace {

using detail::read_number;
using detail::where;

// Normalised image coordinates (x/z, y/z) -> distorted normalised coordinates.
Eigen::Vector2d distort_normalised(const PinholeCamera& c, const Eigen::Vector2d& n) {
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  return {x * radial + 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x),
          y * radial + c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y};
}

// Jacobian of distort_normalised with respect to (x, y).
Eigen::Matrix2d distort_jacobian(const PinholeCamera& c, const Eigen::Vector2d& n) {
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  const double dradial_dr2 = c.k1 + r2 * (2.0 * c.k2 + 3.0 * r2 * c.k3);
  Eigen::Matrix2d J;
  J(0, 0) = radial + x * dradial_dr2 * 2.0 * x + 2.0 * c.p1 * y + c.p2 * 6.0 * x;
  J(0, 1) = x * dradial_dr2 * 2.0 * y + 2.0 * c.p1 * x + c.p2 * 2.0 * y;
  J(1, 0) = y * dradial_dr2 * 2.0 * x + c.p1 * 2.0 * x + 2.0 * c.p2 * y;
  J(1, 1) = radial + y * dradial_dr2 * 2.0 * y + c.p1 * 6.0 * y + 2.0 * c.p2 * x;
  return J;
}

// Reads the first present key of `keys` (its name into *used); throws naming
// all of them when none is present.
double require_number(const cv::FileStorage& fs, const std::string& path,
                      std::initializer_list<const char*> keys, std::string* used = nullptr) {
  double value = 0;
  for (const char* k : keys)
    if (read_number(fs, path, k, value)) {
      if (used) *used = k;
      return value;
    }
  std::string names;
  for (const char* k : keys) names += (names.empty() ? "" : "' or '") + std::string(k);
  throw std::runtime_error("camera calibration " + path + ": missing key '" + names + "'");
}

double optional_number(const cv::FileStorage& fs, const std::string& path,
                       std::initializer_list<const char*> keys, double fallback, std::string* used = nullptr) {
  double value = 0;
  for (const char* k : keys)
    if (read_number(fs, path, k, value)) {
      if (used) *used = k;
      return value;
    }
  if (used) *used = *keys.begin();
  return fallback;
}

// The largest distance of an image corner from the principal point, in
// normalised (distorted) coordinates.
double corner_radius(const PinholeCamera& c) {
  double r = 0;
  for (const double u : {0.0, static_cast<double>(c.width)})
    for (const double v : {0.0, static_cast<double>(c.height)})
      r = std::max(r, std::hypot((u - c.cx) / c.fx, (v - c.cy) / c.fy));
  return r;
}

// The undistorted radius whose distorted radius is `distorted`, for a
// distortion that does not fold before it; NaN when none up to a 100-wide
// normalised radius (beyond any pinhole field of view).
double undistorted_radius(const PinholeCamera& c, double distorted) {
  auto radial = [&](double r) {
    const double r2 = r * r;
    return r * (1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3)));
  };
  double lo = 0, hi = distorted;
  while (radial(hi) < distorted) {
    if (hi > 100) return NAN;
    lo = hi;
    hi *= 2;
  }
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    (radial(mid) < distorted ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double distortion_fold_radius_px(const PinholeCamera& c) {
  if (c.k1 == 0 && c.k2 == 0 && c.k3 == 0) return -1;
  // d/dr of r (1 + k1 r^2 + k2 r^4 + k3 r^6): zero where two radii begin to
  // map to one; followed outwards until the distorted radius passes the corner.
  const double corner = corner_radius(c);
  const double step = corner / 20000.0;
  for (double r = 0;; r += step) {
    const double r2 = r * r;
    const double distorted = r * (1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3)));
    if (distorted >= corner) return -1;
    if (1.0 + r2 * (3.0 * c.k1 + r2 * (5.0 * c.k2 + r2 * 7.0 * c.k3)) <= 0.0)
      return distorted * std::min(c.fx, c.fy);
    if (r > 100 * corner + 100) return -1;  // creeping towards the corner without folding
  }
}

std::vector<std::string> calibration_warnings(const PinholeCamera& c) {
  std::vector<std::string> w;
  auto text = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  if (std::abs(c.cx - 0.5 * c.width) > 0.2 * c.width || std::abs(c.cy - 0.5 * c.height) > 0.2 * c.height)
    w.push_back("the principal point (" + text(c.cx) + ", " + text(c.cy) + ") is far from the image centre (" +
                text(0.5 * c.width) + ", " + text(0.5 * c.height) + ")");
  if (c.fx > 1.25 * c.fy || c.fy > 1.25 * c.fx)
    w.push_back("the focal lengths differ by more than 25% (fx " + text(c.fx) + ", fy " + text(c.fy) + ")");
  const double fov_deg = 2.0 * std::atan(0.5 * c.width / c.fx) * 180.0 / M_PI;
  if (fov_deg < 5.0 || fov_deg > 150.0)
    w.push_back("the horizontal field of view is " + text(fov_deg) + " degrees (fx " + text(c.fx) + " for " +
                std::to_string(c.width) + " pixels)");
  if (c.k1 != 0 || c.k2 != 0 || c.k3 != 0) {
    const double corner = corner_radius(c);
    const double undistorted = undistorted_radius(c, corner);
    if (!std::isfinite(undistorted) || undistorted < 0.5 * corner || undistorted > 2.0 * corner)
      w.push_back("the radial distortion (k1 " + text(c.k1) + ", k2 " + text(c.k2) + ", k3 " + text(c.k3) +
                  ") moves the image's corner from " + text(corner) + " to " + text(undistorted) +
                  " (normalised radius)");
  }
  return w;
}

bool PinholeCamera::has_distortion() const {
  return k1 != 0.0 || k2 != 0.0 || p1 != 0.0 || p2 != 0.0 || k3 != 0.0;
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector2d PinholeCamera::project(const Eigen::Vector3d& p_cam) const {
  const Eigen::Vector2d n(p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z());
  const Eigen::Vector2d d = has_distortion() ? distort_normalised(*this, n) : n;
  return {fx * d.x() + cx, fy * d.y() + cy};
}

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& ideal_px) const {
  if (!has_distortion()) return ideal_px;
  const Eigen::Vector2d n((ideal_px.x() - cx) / fx, (ideal_px.y() - cy) / fy);
  const Eigen::Vector2d d = distort_normalised(*this, n);
  return {fx * d.x() + cx, fy * d.y() + cy};
}

Eigen::Vector2d PinholeCamera::undistort(const Eigen::Vector2d& distorted_px) const {
  if (!has_distortion()) return distorted_px;
  const Eigen::Vector2d target((distorted_px.x() - cx) / fx, (distorted_px.y() - cy) / fy);
  // Newton's method on distort_normalised(n) = target, started at the target;
  // converges in a few steps inside the image for realistic lenses.
  Eigen::Vector2d n = target;
  for (int it = 0; it < 20; ++it) {
    const Eigen::Vector2d residual = distort_normalised(*this, n) - target;
    if (residual.squaredNorm() < 1e-24) break;
    const Eigen::Matrix2d J = distort_jacobian(*this, n);
    if (std::abs(J.determinant()) < 1e-12) break;  // fold of the model: keep best estimate
    n -= J.inverse() * residual;
  }
  return {fx * n.x() + cx, fy * n.y() + cy};
}

Eigen::Vector3d PinholeCamera::unproject(const Eigen::Vector2d& distorted_px) const {
  const Eigen::Vector2d ideal = undistort(distorted_px);
  return {(ideal.x() - cx) / fx, (ideal.y() - cy) / fy, 1.0};
}

PinholeCamera load_camera_yaml(const std::string& path) {
  const cv::FileStorage fs = detail::open_yaml(path);
  const cv::FileNode type = fs["Camera.type"];
  if (!type.empty() && type.isString()) {
    const std::string t = static_cast<std::string>(type);
    if (t != "PinHole")
      throw std::runtime_error(where(path, "Camera.type") + " is '" + t +
                               "'; only PinHole is supported");
  }
  PinholeCamera c;
  std::string fx_key, fy_key, cx_key, cy_key, k1_key, k2_key, k3_key;
  c.fx = require_number(fs, path, {"Camera1.fx", "Camera.fx"}, &fx_key);
  c.fy = require_number(fs, path, {"Camera1.fy", "Camera.fy"}, &fy_key);
  c.cx = require_number(fs, path, {"Camera1.cx", "Camera.cx"}, &cx_key);
  c.cy = require_number(fs, path, {"Camera1.cy", "Camera.cy"}, &cy_key);
  c.k1 = optional_number(fs, path, {"Camera1.k1", "Camera.k1"}, 0.0, &k1_key);
  c.k2 = optional_number(fs, path, {"Camera1.k2", "Camera.k2"}, 0.0, &k2_key);
  c.p1 = optional_number(fs, path, {"Camera1.p1", "Camera.p1"}, 0.0);
  c.p2 = optional_number(fs, path, {"Camera1.p2", "Camera.p2"}, 0.0);
  c.k3 = optional_number(fs, path, {"Camera1.k3", "Camera.k3"}, 0.0, &k3_key);
  const double w = require_number(fs, path, {"Camera.width"});
  const double h = require_number(fs, path, {"Camera.height"});
  c.fps = require_number(fs, path, {"Camera.fps"});
  c.rgb = optional_number(fs, path, {"Camera.RGB"}, 0.0) != 0.0;
  // The upper bound keeps the int conversion defined; no sensor is 65536 wide.
  if (!(w >= 1 && h >= 1 && w <= 65536 && h <= 65536) || w != std::floor(w) || h != std::floor(h))
    throw std::runtime_error(where(path, "Camera.width/Camera.height") +
                             " must be positive integers up to 65536");
  c.width = static_cast<int>(w);
  c.height = static_cast<int>(h);
  auto number = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  if (c.fx <= 0) throw std::runtime_error(where(path, fx_key) + " is " + number(c.fx) + ": it must be > 0");
  if (c.fy <= 0) throw std::runtime_error(where(path, fy_key) + " is " + number(c.fy) + ": it must be > 0");
  if (c.fps <= 0) throw std::runtime_error(where(path, "Camera.fps") + " must be > 0");
  // Within an image size of the image: a principal point farther out is no lens's.
  if (c.cx < -c.width || c.cx > 2.0 * c.width)
    throw std::runtime_error(where(path, cx_key) + " is " + number(c.cx) + ": the principal point must lie within [" +
                             number(-c.width) + ", " + number(2.0 * c.width) + "] for an image " +
                             std::to_string(c.width) + " wide");
  if (c.cy < -c.height || c.cy > 2.0 * c.height)
    throw std::runtime_error(where(path, cy_key) + " is " + number(c.cy) + ": the principal point must lie within [" +
                             number(-c.height) + ", " + number(2.0 * c.height) + "] for an image " +
                             std::to_string(c.height) + " high");
  const double fold = distortion_fold_radius_px(c);
  if (fold >= 0)
    throw std::runtime_error("camera calibration " + path + ": keys '" + k1_key + "', '" + k2_key + "', '" + k3_key +
                             "' (" + number(c.k1) + ", " + number(c.k2) + ", " + number(c.k3) +
                             "): the radial distortion folds back " + number(fold) +
                             " pixels from the principal point, inside the image, where two points of the scene "
                             "would meet in one pixel");
  return c;
}

void save_camera_yaml(const PinholeCamera& c, const std::string& path) {
  std::ostringstream o;
  o << std::setprecision(12);
  o << "%YAML:1.0\n"
    << "# Pinhole camera with radial-tangential distortion, ORB-SLAM3 v1.0 format.\n"
    << "File.version: \"1.0\"\n"
    << "Camera.type: \"PinHole\"\n"
    << "Camera1.fx: " << std::fixed << c.fx << "\n"
    << "Camera1.fy: " << c.fy << "\n"
    << "Camera1.cx: " << c.cx << "\n"
    << "Camera1.cy: " << c.cy << "\n"
    << "Camera1.k1: " << c.k1 << "\n"
    << "Camera1.k2: " << c.k2 << "\n"
    << "Camera1.p1: " << c.p1 << "\n"
    << "Camera1.p2: " << c.p2 << "\n"
    << "Camera1.k3: " << c.k3 << "\n"
    << std::defaultfloat
    << "Camera.width: " << c.width << "\n"
    << "Camera.height: " << c.height << "\n"
    << "Camera.fps: " << c.fps << "\n"
    << "# Colour order of the images (0: BGR, 1: RGB). It is ignored if images are grayscale.\n"
    << "Camera.RGB: " << (c.rgb ? 1 : 0) << "\n";
  std::ofstream f(path);
  if (!f) throw std::runtime_error("camera calibration " + path + ": cannot be written");
  f << o.str();
  if (!f) throw std::runtime_error("camera calibration " + path + ": write failed");
}

PinholeCamera paper_camera(bool with_distortion) {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.fx = 615.370616;
  c.fy = 614.814093;
  c.cx = 317.848201;
  c.cy = 239.591827;
  if (with_distortion) {
    c.k1 = -0.286117;
    c.k2 = 0.179157;
    c.p1 = -0.001363;
    c.p2 = 0.001407;
    c.k3 = 0.0;
  }
  c.fps = 20.0;
  c.rgb = false;
  return c;
}

}  // namespace aie::camera
