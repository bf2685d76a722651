// Smooth ROV trajectories over the pool, sampled at the camera rate.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

#include "aie/sim/scene.hpp"

namespace aie::sim {

struct TimedPose {
  double timestamp = 0;         // s
  Eigen::Isometry3d T_wc;       // camera-to-world (camera x right, y down, z forward)
};

struct TrajectoryOptions {
  std::string shape = "loop";   // loop | lawnmower | figure8
  int frames = 400;
  double fps = 20.0;
  double speed = 0.2;           // m/s, mean speed along the path
  double altitude = 0.8;        // m above the floor's base plane (camera height)
  double tilt_deg = 30.0;       // optical axis tilt from straight down towards the heading
  double start_time = 0.0;      // timestamp of the first frame
};

// Throws std::invalid_argument for an unknown shape or bad numbers.
std::vector<TimedPose> make_trajectory(const TrajectoryOptions& options, const SceneOptions& pool,
                                       std::uint64_t seed);
std::vector<std::string> trajectory_shapes();

// Camera-to-world rotation looking along `heading` (rad, from +x towards +y)
// tilted `tilt` (rad) from straight down, with small roll and pitch (rad).
Eigen::Matrix3d camera_orientation(double heading, double tilt, double roll, double pitch);

}  // namespace aie::sim
