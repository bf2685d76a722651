// host/eval's same-place check on the simulator's geometry (the paper's
// camera 0.8 m above a floor, tilted 30 deg from straight down towards the
// heading): a revisit shares the view, a look-alike across the pool does not,
// and the truth lookup finds a pose by its time.
#include "aie/eval/same_place.hpp"
#include "aie/eval/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace aie::eval;

namespace {

const ViewCamera kCamera{615.37, 614.81, 317.85, 239.59, 640, 480};
const SceneSurface kFloor{Eigen::Vector3d::UnitZ(), 0.0, 4.0};
constexpr double kPi = 3.141592653589793;

// Camera-to-world pose at (x, y, altitude) heading `yaw_deg` in the floor's
// plane, the optical axis 30 deg from straight down towards the heading.
Eigen::Isometry3d rov_pose(double x, double y, double yaw_deg, double altitude = 0.8, double tilt_deg = 30) {
  const double yaw = yaw_deg * kPi / 180, tilt = tilt_deg * kPi / 180;
  const Eigen::Vector3d heading(std::cos(yaw), std::sin(yaw), 0);
  const Eigen::Vector3d z = (std::cos(tilt) * -Eigen::Vector3d::UnitZ() + std::sin(tilt) * heading).normalized();
  const Eigen::Vector3d xr = heading.cross(Eigen::Vector3d::UnitZ()).normalized();  // right of the heading
  const Eigen::Vector3d yd = z.cross(xr);                                            // image down
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = xr;
  T.linear().col(1) = yd;
  T.linear().col(2) = z;
  T.translation() = Eigen::Vector3d(x, y, altitude);
  return T;
}

}  // namespace

TEST(SamePlace, AViewSharesAllOfItselfAndASmallStepKeepsMostOfIt) {
  const auto a = rov_pose(1.0, 1.0, 0);
  EXPECT_NEAR(view_share(a, a, kCamera, kFloor), 1.0, 1e-9);
  const SamePlace step = judge_same_place(a, rov_pose(1.1, 1.05, 10), kCamera, kFloor);
  EXPECT_TRUE(step.same);
  EXPECT_GT(step.shared_view, 0.6);
  EXPECT_NEAR(step.centre_distance_m, std::hypot(0.1, 0.05), 1e-9);
}

TEST(SamePlace, TheOtherEndOfThePoolIsNotTheSamePlace) {
  // 1.5 m apart along the pool, same heading: the footprints (about 1 m
  // across) do not touch.
  const SamePlace far = judge_same_place(rov_pose(0.75, 1.0, 0), rov_pose(2.25, 1.0, 0), kCamera, kFloor);
  EXPECT_FALSE(far.same);
  EXPECT_EQ(far.shared_view, 0.0);
  EXPECT_NEAR(far.centre_distance_m, 1.5, 1e-9);
  // Beside each other but looking away from each other: the views part.
  const SamePlace away = judge_same_place(rov_pose(1.5, 1.0, 90), rov_pose(1.5, 0.9, -90), kCamera, kFloor);
  EXPECT_FALSE(away.same) << away.shared_view;
  EXPECT_NEAR(away.axis_angle_deg, 60, 1e-6);
}

TEST(SamePlace, OppositeHeadingsOverTheSameSpotShareTheView) {
  // Both look at the floor point (1.5, 1.0): each from 0.46 m on its side.
  const double back = 0.8 * std::tan(30 * kPi / 180);
  const SamePlace s = judge_same_place(rov_pose(1.5 - back, 1.0, 0), rov_pose(1.5 + back, 1.0, 180), kCamera, kFloor);
  EXPECT_TRUE(s.same) << s.shared_view;
  EXPECT_NEAR(s.centre_distance_m, 2 * back, 1e-9);
  EXPECT_NEAR(s.axis_angle_deg, 60, 1e-6);
}

TEST(SamePlace, TheThresholdIsTheRules) {
  const auto a = rov_pose(1.0, 1.0, 0), b = rov_pose(1.45, 1.0, 0);
  const double share = judge_same_place(a, b, kCamera, kFloor).shared_view;
  ASSERT_GT(share, 0.05);
  ASSERT_LT(share, 0.95);
  EXPECT_TRUE(judge_same_place(a, b, kCamera, kFloor, SamePlaceRule{share - 0.01}).same);
  EXPECT_FALSE(judge_same_place(a, b, kCamera, kFloor, SamePlaceRule{share + 0.01}).same);
}

TEST(SamePlace, ACameraWithoutAnImageSharesNothing) {
  const auto a = rov_pose(1.0, 1.0, 0);
  EXPECT_EQ(view_share(a, a, ViewCamera{}, kFloor), 0.0);
}

TEST(PoseNear, FindsThePoseOfATimeWithinTheTolerance) {
  Trajectory t;
  for (int i = 0; i < 10; ++i) {
    StampedPose p;
    p.timestamp = 0.05 * i;
    p.t = Eigen::Vector3d(i, 0, 0);
    t.poses.push_back(p);
  }
  const StampedPose* p = pose_near(t, 0.151);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->t.x(), 3);
  ASSERT_NE(pose_near(t, 0.0249, 0.03), nullptr);
  EXPECT_EQ(pose_near(t, 0.0249, 0.03)->t.x(), 0);  // the nearer of the two around it
  EXPECT_EQ(pose_near(t, 0.0251, 0.03)->t.x(), 1);
  EXPECT_EQ(pose_near(t, 0.0249), nullptr);  // 0.0249 s from the nearest: beyond 0.02
  EXPECT_EQ(pose_near(t, 0.5, 0.02), nullptr);  // after the last pose by more than the tolerance
  EXPECT_EQ(pose_near(t, -0.03), nullptr);
  EXPECT_EQ(pose_near(t, std::nan("")), nullptr);
  EXPECT_EQ(pose_near(Trajectory{}, 0.0), nullptr);
}
