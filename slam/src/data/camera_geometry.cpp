#include "aie/slam/data/camera_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace aie::slam {

ScalePyramid::ScalePyramid(int levels_in, double factor) : levels(levels_in), scale_factor(factor) {
  if (levels < 1 || levels > 16) throw std::invalid_argument("ScalePyramid: levels must be in [1, 16], got " + std::to_string(levels));
  if (!(factor > 1.0 && factor < 2.5)) throw std::invalid_argument("ScalePyramid: scale_factor must be in (1, 2.5), got " + std::to_string(factor));
  log_scale_factor = std::log(factor);
  for (int l = 0; l < levels; ++l) {
    const double s = std::pow(factor, l);
    scale.push_back(s);
    inv_scale.push_back(1.0 / s);
    sigma2.push_back(s * s);
    inv_sigma2.push_back(1.0 / (s * s));
  }
}

CameraGeometry::CameraGeometry(const aie::camera::PinholeCamera& cam) : camera(cam) {
  if (cam.width <= 0 || cam.height <= 0) throw std::invalid_argument("camera: width and height must be positive");
  if (!(cam.fx > 0 && cam.fy > 0)) throw std::invalid_argument("camera: fx and fy must be positive");
  fx = cam.fx;
  fy = cam.fy;
  cx = cam.cx;
  cy = cam.cy;
  K = cam.K();
  if (cam.has_distortion()) {
    // The undistorted image's bounds: undistort points along the border.
    min_x = min_y = 1e18;
    max_x = max_y = -1e18;
    const int steps = 32;
    for (int i = 0; i <= steps; ++i) {
      const double u = (cam.width - 1) * i / double(steps), v = (cam.height - 1) * i / double(steps);
      for (const Eigen::Vector2d& d : {Eigen::Vector2d(u, 0), Eigen::Vector2d(u, cam.height - 1),
                                       Eigen::Vector2d(0, v), Eigen::Vector2d(cam.width - 1, v)}) {
        const Eigen::Vector2d p = cam.undistort(d);
        min_x = std::min(min_x, p.x());
        max_x = std::max(max_x, p.x());
        min_y = std::min(min_y, p.y());
        max_y = std::max(max_y, p.y());
      }
    }
    if (!std::isfinite(min_x) || !std::isfinite(max_x) || !std::isfinite(min_y) || !std::isfinite(max_y))
      throw std::invalid_argument("camera: distortion model gives a non-finite undistorted image border");
  } else {
    min_x = 0;
    min_y = 0;
    max_x = cam.width;
    max_y = cam.height;
  }
}

}  // namespace aie::slam
