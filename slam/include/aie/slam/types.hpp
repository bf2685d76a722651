// Small value types shared by the SLAM modules and its users.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <string>

namespace aie::slam {

enum class TrackingState { NotInitialized, Ok, Lost };
const char* to_string(TrackingState state);

// Why a two-view initialisation attempt was refused.
enum class InitFailure { TooFewFeatures, TooFewMatches, LowParallax, Ambiguous, TooFewTriangulated, BundleAdjustment };
const char* to_string(InitFailure reason);

struct StampedPose {
  double timestamp = 0;
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  uint64_t map_id = 0;  // poses of different maps are in different frames and scales
};

}  // namespace aie::slam
