// Whether two ground-truth camera poses show the same place: the check of a
// loop closure or a map merge against the truth. A SLAM system that closes a
// loop claims that two keyframes see the same scene; the truth says how much
// of the scene they share. The rule and why: docs/design/0022-judging-places.md.
#pragma once

#include <Eigen/Geometry>

namespace aie::eval {

// An ideal pinhole (the views are compared in its image; distortion moves a
// border pixel by a few pixels, which the rule's margin does not feel).
struct ViewCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
};

// Where the views' rays meet the scene: the plane {x : normal . x = offset}
// of the world (a pool's or a seabed's floor), a ray that meets it behind the
// camera or further than max_range_m away ending at max_range_m (the water
// hides what is further). Without a known plane, offset far below the camera
// makes every ray end at max_range_m: a scene at one depth.
struct SceneSurface {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0;
  double max_range_m = 5;
};

// The part of view A's scene that view B sees: the rays of a grid x grid of
// A's pixels end on the surface, and the share of those points that project
// in front of B and inside its image (occlusion is not modelled).
double view_share(const Eigen::Isometry3d& T_world_a, const Eigen::Isometry3d& T_world_b, const ViewCamera& camera,
                  const SceneSurface& surface, int grid = 24);

struct SamePlaceRule {
  // Two keyframes whose views share less than this of the scene (the larger
  // of A's share seen by B and B's seen by A) are not the same place: their
  // views meet at most at the edges. The true loops and merges known when
  // it was set shared 0.17-0.80 (the design note's calibration), so it sits
  // well below the weakest true one rather than at it.
  double min_shared_view = 0.05;
};

struct SamePlace {
  double centre_distance_m = 0;  // between the two camera centres
  double axis_angle_deg = 0;     // between the two optical axes
  double shared_view = 0;        // max(view_share(a, b), view_share(b, a))
  bool same = false;             // shared_view >= rule.min_shared_view
};

SamePlace judge_same_place(const Eigen::Isometry3d& T_world_a, const Eigen::Isometry3d& T_world_b,
                           const ViewCamera& camera, const SceneSurface& surface, const SamePlaceRule& rule = {});

}  // namespace aie::eval
