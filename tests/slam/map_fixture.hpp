// Builds frames, keyframes and points with exact known geometry (no images):
// keypoints are the projections of known 3D points, plus optional noise.
#pragma once

#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "aie/slam/data/map.hpp"
#include "synthetic_scene.hpp"

namespace aie::slam::test {

// A frame at T_cw of these features, with no matches yet, as the core's
// frames start (timestamps 20 per second).
inline Frame assemble_frame(uint64_t id, const Eigen::Isometry3d& T_cw, std::shared_ptr<const CameraGeometry> camera,
                            std::shared_ptr<const ScalePyramid> pyramid, std::shared_ptr<Features> features) {
  Frame frame;
  frame.id = id;
  frame.timestamp = 0.05 * id;
  frame.camera = std::move(camera);
  frame.pyramid = std::move(pyramid);
  frame.T_cw = T_cw;
  frame.map_points.assign(features->size(), nullptr);
  frame.outlier.assign(features->size(), false);
  frame.features = std::move(features);
  return frame;
}

struct MapFixture {
  std::shared_ptr<const CameraGeometry> camera = std::make_shared<CameraGeometry>(test_camera());
  std::shared_ptr<const ScalePyramid> pyramid = std::make_shared<ScalePyramid>(8, 1.2);
  std::vector<Eigen::Vector3d> world_points;
  std::mt19937 rng{5};

  // Points in a slab 4..6 m in front of the origin camera.
  void make_points(int n) {
    std::uniform_real_distribution<double> u(-1, 1), z(4, 6);
    for (int i = 0; i < n; ++i) world_points.emplace_back(1.8 * u(rng), 1.3 * u(rng), z(rng));
  }
  // A frame at T_cw seeing every point (keypoint i <-> world point i), level `level`.
  Frame make_frame(uint64_t id, const Eigen::Isometry3d& T_cw, double noise_px, int level = 0) {
    std::normal_distribution<double> noise(0, noise_px);
    auto f = std::make_shared<Features>();
    for (const auto& X : world_points) {
      const Eigen::Vector3d pc = T_cw * X;
      Eigen::Vector2d px = camera->project(pc);
      if (noise_px > 0) px += Eigen::Vector2d(noise(rng), noise(rng));
      cv::KeyPoint kp(cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y())), 31.0f, 0.0f, 1.0f, level);
      f->keypoints.push_back(kp);
      f->undistorted.push_back(px);
    }
    f->descriptors = cv::Mat::zeros(static_cast<int>(world_points.size()), 32, CV_8U);
    f->grid.build(f->undistorted, *camera);
    return assemble_frame(id, T_cw, camera, pyramid, f);
  }
};

// Camera k of a row moving along +x, looking along +z.
inline Eigen::Isometry3d row_pose(int k, double step = 0.15) {
  Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
  T_wc.translation() = Eigen::Vector3d(step * k, 0.02 * k, 0);
  return T_wc.inverse();
}

inline Eigen::Isometry3d perturbed(const Eigen::Isometry3d& T, double metres, double degrees, std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  d.linear() = Eigen::AngleAxisd(degrees * M_PI / 180.0, Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized()).toRotationMatrix();
  d.translation() = metres * Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  return d * T;
}

inline double translation_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.inverse().translation() - b.inverse().translation()).norm();
}

inline double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle() * 180.0 / M_PI;
}

}  // namespace aie::slam::test
