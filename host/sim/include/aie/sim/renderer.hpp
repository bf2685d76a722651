// Renders the pool as seen by a pinhole camera (with optional lens distortion)
// under a water condition: per-pixel ray / heightfield intersection, mip-mapped
// texture, then the water model and sensor noise.
#pragma once

#include <opencv2/core.hpp>

#include <Eigen/Geometry>

#include <cstdint>

#include "aie/camera/pinhole_camera.hpp"
#include "aie/sim/scene.hpp"
#include "aie/sim/water.hpp"

namespace aie::sim {

struct RenderOutput {
  cv::Mat image;  // CV_8UC3 BGR, what the camera records
  cv::Mat range;  // CV_32F, metres from the camera centre along the ray; +inf where nothing is hit
  cv::Mat surface_id;  // CV_8U: 0 none (water surface), 1 floor, 2 wall
};

class Renderer {
 public:
  Renderer(const Scene& scene, const camera::PinholeCamera& camera);

  // noise_seed makes noise and marine snow deterministic per frame.
  void render(const Eigen::Isometry3d& T_wc, const WaterParams& water, std::uint64_t noise_seed,
              RenderOutput& out) const;

  // Geometry only (no water, no noise): range along each ray and what it hit.
  void render_geometry(const Eigen::Isometry3d& T_wc, RenderOutput& out) const;

  // Intersects the world ray o + t d (t > 0) with the pool; returns the hit
  // distance t (+inf for none) and the surface id; for floor hits also the
  // height gradient there (for shading).
  double intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, int& surface,
                   double* dhdx = nullptr, double* dhdy = nullptr) const;

  const camera::PinholeCamera& camera() const { return camera_; }

 private:
  const Scene& scene_;
  camera::PinholeCamera camera_;
  std::vector<Eigen::Vector3f> rays_;  // per pixel, camera frame, z = 1 (distortion applied)
};

}  // namespace aie::sim
