#include "aie/camera/pinhole_camera.hpp"

#include "yaml_keys.hpp"

#include <Eigen/Dense>
#include <opencv2/core.hpp>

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

// Reads the first present key of `keys`; throws naming all of them when none is present.
double require_number(const cv::FileStorage& fs, const std::string& path,
                      std::initializer_list<const char*> keys) {
  double value = 0;
  for (const char* k : keys)
    if (read_number(fs, path, k, value)) return value;
  std::string names;
  for (const char* k : keys) names += (names.empty() ? "" : "' or '") + std::string(k);
  throw std::runtime_error("camera calibration " + path + ": missing key '" + names + "'");
}

double optional_number(const cv::FileStorage& fs, const std::string& path,
                       std::initializer_list<const char*> keys, double fallback) {
  double value = 0;
  for (const char* k : keys)
    if (read_number(fs, path, k, value)) return value;
  return fallback;
}

}  // namespace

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
  c.fx = require_number(fs, path, {"Camera1.fx", "Camera.fx"});
  c.fy = require_number(fs, path, {"Camera1.fy", "Camera.fy"});
  c.cx = require_number(fs, path, {"Camera1.cx", "Camera.cx"});
  c.cy = require_number(fs, path, {"Camera1.cy", "Camera.cy"});
  c.k1 = optional_number(fs, path, {"Camera1.k1", "Camera.k1"}, 0.0);
  c.k2 = optional_number(fs, path, {"Camera1.k2", "Camera.k2"}, 0.0);
  c.p1 = optional_number(fs, path, {"Camera1.p1", "Camera.p1"}, 0.0);
  c.p2 = optional_number(fs, path, {"Camera1.p2", "Camera.p2"}, 0.0);
  c.k3 = optional_number(fs, path, {"Camera1.k3", "Camera.k3"}, 0.0);
  const double w = require_number(fs, path, {"Camera.width"});
  const double h = require_number(fs, path, {"Camera.height"});
  c.fps = require_number(fs, path, {"Camera.fps"});
  c.rgb = optional_number(fs, path, {"Camera.RGB"}, 0.0) != 0.0;
  if (w < 1 || h < 1 || w != std::floor(w) || h != std::floor(h))
    throw std::runtime_error(where(path, "Camera.width/Camera.height") +
                             " must be positive integers");
  c.width = static_cast<int>(w);
  c.height = static_cast<int>(h);
  if (c.fx <= 0) throw std::runtime_error(where(path, "fx") + " must be > 0");
  if (c.fy <= 0) throw std::runtime_error(where(path, "fy") + " must be > 0");
  if (c.fps <= 0) throw std::runtime_error(where(path, "Camera.fps") + " must be > 0");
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
