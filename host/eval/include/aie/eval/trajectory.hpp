// Trajectories (timestamped camera-to-world poses) and their file formats.
#pragma once

#include <Eigen/Geometry>

#include <ostream>
#include <string>
#include <vector>

namespace aie::eval {

struct StampedPose {
  double timestamp = 0;  // s
  Eigen::Vector3d t = Eigen::Vector3d::Zero();              // position in the world
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();    // camera-to-world rotation
  Eigen::Isometry3d matrix() const;
};

struct Trajectory {
  std::vector<StampedPose> poses;  // sorted by timestamp
  size_t size() const { return poses.size(); }
  bool empty() const { return poses.empty(); }
};

// The pose nearest in time to `timestamp`, if one lies within max_dt
// seconds (the truth of an event that happened at a frame); else null.
const StampedPose* pose_near(const Trajectory& trajectory, double timestamp, double max_dt = 0.02);

// TUM RGB-D format: "timestamp tx ty tz qx qy qz qw" per line, '#' comments.
// Throws std::runtime_error naming path:line for a malformed line, a
// non-finite number, a zero quaternion or timestamps out of order.
Trajectory read_tum(const std::string& path);
void write_tum(const Trajectory& trajectory, const std::string& path);
void write_tum(const Trajectory& trajectory, std::ostream& out);

// KITTI odometry format: 12 numbers per line (3x4 [R|t] row-major). KITTI has
// no timestamps: they come from `times_path` (one per line) when given, else
// the pose index / fps.
Trajectory read_kitti(const std::string& path, const std::string& times_path = "", double fps = 10.0);

// EuRoC ASL ground truth CSV: "timestamp_ns, px, py, pz, qw, qx, qy, qz, ...".
Trajectory read_euroc_csv(const std::string& path);

// Detects the format from the content: 8 numbers per line -> TUM, 12 -> KITTI,
// comma-separated with >= 8 columns -> EuRoC CSV.
Trajectory read_trajectory(const std::string& path);

}  // namespace aie::eval
