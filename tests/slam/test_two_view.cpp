#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "aie/slam/geometry/two_view.hpp"

namespace aie::slam {
namespace {

struct Scene {
  Eigen::Matrix3d K;
  std::vector<Eigen::Vector3d> points;  // camera-1 frame
  std::vector<Eigen::Vector2d> x1, x2;
};

Eigen::Matrix3d test_K() {
  Eigen::Matrix3d K;
  K << 450, 0, 320, 0, 450, 240, 0, 0, 1;
  return K;
}

Eigen::Vector2d project(const Eigen::Matrix3d& K, const Eigen::Vector3d& p) { return (K * p).hnormalized(); }

// planar: points on a tilted plane 4 m away; otherwise a box of depths 3..7 m.
Scene make_scene(const Eigen::Matrix3d& R21, const Eigen::Vector3d& t21, bool planar, double noise_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), depth(3, 7);
  std::normal_distribution<double> noise(0, noise_px);
  Scene s;
  s.K = test_K();
  while (s.points.size() < 300) {
    Eigen::Vector3d p;
    if (planar) {
      p = Eigen::Vector3d(2.0 * u(rng), 1.5 * u(rng), 0);
      p.z() = 4.0 + 0.3 * p.x();
    } else {
      const double z = depth(rng);
      p = Eigen::Vector3d(0.6 * z * u(rng), 0.45 * z * u(rng), z);
    }
    const Eigen::Vector3d q = R21 * p + t21;
    if (q.z() <= 0.5) continue;
    const Eigen::Vector2d a = project(s.K, p), b = project(s.K, q);
    if (a.x() < 0 || a.x() > 640 || a.y() < 0 || a.y() > 480 || b.x() < 0 || b.x() > 640 || b.y() < 0 || b.y() > 480) continue;
    s.points.push_back(p);
    s.x1.push_back(a + Eigen::Vector2d(noise(rng), noise(rng)));
    s.x2.push_back(b + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  return s;
}

double rotation_error_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

double direction_error_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

const Eigen::Matrix3d kR21 = Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
const Eigen::Vector3d kT21(-0.4, 0.05, 0.1);

TEST(TwoView, GeneralSceneSelectsFundamentalAndRecoversMotion) {
  const Scene s = make_scene(kR21, kT21, false, 0.5, 1);
  const TwoViewResult r = reconstruct_two_view(s.x1, s.x2, s.K, TwoViewParams{});
  ASSERT_TRUE(r.ok) << to_string(r.failure);
  EXPECT_FALSE(r.used_homography);
  EXPECT_LT(rotation_error_deg(r.R21, kR21), 0.3);
  EXPECT_LT(direction_error_deg(r.t21, kT21), 2.0);
  EXPECT_GT(r.triangulated_count, 270);
  // Points match the truth up to the unknown scale.
  const double scale = kT21.norm();
  double worst = 0;
  for (size_t i = 0; i < s.points.size(); ++i)
    if (r.triangulated[i]) worst = std::max(worst, (r.points[i] * scale - s.points[i]).norm() / s.points[i].norm());
  EXPECT_LT(worst, 0.1);
}

TEST(TwoView, PlanarSceneSelectsHomographyAndRecoversMotion) {
  const Scene s = make_scene(kR21, kT21, true, 0.5, 2);
  const TwoViewResult r = reconstruct_two_view(s.x1, s.x2, s.K, TwoViewParams{});
  ASSERT_TRUE(r.ok) << to_string(r.failure);
  EXPECT_TRUE(r.used_homography);
  EXPECT_LT(rotation_error_deg(r.R21, kR21), 0.5);
  EXPECT_LT(direction_error_deg(r.t21, kT21), 3.0);
  EXPECT_GT(r.triangulated_count, 250);
}

TEST(TwoView, PureRotationIsRefusedForLowParallax) {
  const Scene s = make_scene(kR21, Eigen::Vector3d::Zero(), false, 0.5, 3);
  const TwoViewResult r = reconstruct_two_view(s.x1, s.x2, s.K, TwoViewParams{});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, InitFailure::LowParallax) << to_string(r.failure);
}

TEST(TwoView, TooFewCorrespondencesAreRefused) {
  const Scene s = make_scene(kR21, kT21, false, 0.5, 4);
  std::vector<Eigen::Vector2d> a(s.x1.begin(), s.x1.begin() + 5), b(s.x2.begin(), s.x2.begin() + 5);
  const TwoViewResult r = reconstruct_two_view(a, b, s.K, TwoViewParams{});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, InitFailure::TooFewMatches);
}

TEST(TwoView, SameSeedSameResult) {
  const Scene s = make_scene(kR21, kT21, false, 1.0, 5);
  TwoViewParams p;
  p.seed = 42;
  const TwoViewResult a = reconstruct_two_view(s.x1, s.x2, s.K, p), b = reconstruct_two_view(s.x1, s.x2, s.K, p);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.R21, b.R21);
  EXPECT_EQ(a.t21, b.t21);
}

TEST(TwoView, NoiseFreeModelsSatisfyTheirConstraints) {
  const Scene general = make_scene(kR21, kT21, false, 0.0, 6);
  const Eigen::Matrix3d F = fundamental_8point(general.x1, general.x2);
  const Eigen::Matrix3d Fn = F / F.norm();
  for (size_t i = 0; i < general.x1.size(); ++i) {
    const Eigen::Vector3d l2 = Fn * general.x1[i].homogeneous();
    EXPECT_LT(std::abs(l2.dot(general.x2[i].homogeneous())) / l2.head<2>().norm(), 1e-6);
  }
  const Scene plane = make_scene(kR21, kT21, true, 0.0, 7);
  const Eigen::Matrix3d H = homography_dlt(plane.x1, plane.x2);
  for (size_t i = 0; i < plane.x1.size(); ++i)
    EXPECT_LT(((H * plane.x1[i].homogeneous()).hnormalized() - plane.x2[i]).norm(), 1e-6);
}

// A plane seen obliquely from two views (the pool floor from an ROV): both
// motions of the homography explain every point, so two views cannot choose.
struct PlaneViews {
  Scene scene;
  std::vector<Eigen::Vector2d> x3;  // the same points in a third view
};

PlaneViews oblique_plane(const Eigen::Matrix3d& R31, const Eigen::Vector3d& t31) {
  const Eigen::Matrix3d R21 = Eigen::AngleAxisd(0.5 * M_PI / 180.0, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  const Eigen::Vector3d t21(-0.4, 0.04, 0.08);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  PlaneViews v;
  Scene& s = v.scene;
  s.K = test_K();
  while (s.points.size() < 300) {
    Eigen::Vector3d p(2.0 * u(rng), 1.5 * u(rng), 0);
    p.z() = 4.0 + 0.8 * p.y();
    const Eigen::Vector2d a = project(s.K, p), b = project(s.K, R21 * p + t21), c = project(s.K, R31 * p + t31);
    auto inside = [](const Eigen::Vector2d& x) { return x.x() >= 0 && x.x() <= 640 && x.y() >= 0 && x.y() <= 480; };
    if (!inside(a) || !inside(b) || !inside(c)) continue;
    s.points.push_back(p);
    s.x1.push_back(a);
    s.x2.push_back(b);
    v.x3.push_back(c);
  }
  return v;
}

bool is_motion(const TwoViewMotion& m) {
  const Eigen::Matrix3d R21 = Eigen::AngleAxisd(0.5 * M_PI / 180.0, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  return rotation_error_deg(m.R21, R21) < 0.2 && direction_error_deg(m.t21, Eigen::Vector3d(-0.4, 0.04, 0.08)) < 1.0;
}

// Half way along the motion and a little aside, as the frame before.
const Eigen::Matrix3d kR31 = Eigen::AngleAxisd(0.3 * M_PI / 180.0, Eigen::Vector3d(0.1, 1, 0.3).normalized()).toRotationMatrix();
const Eigen::Vector3d kT31(-0.2, 0.25, 0.04);

TEST(TwoView, APlaneSeenObliquelyLeavesTwoMotions) {
  const PlaneViews v = oblique_plane(kR31, kT31);
  const TwoViewResult r = reconstruct_two_view(v.scene.x1, v.scene.x2, v.scene.K, TwoViewParams{});
  EXPECT_FALSE(r.ok);
  ASSERT_EQ(r.failure, InitFailure::Ambiguous) << to_string(r.failure);
  ASSERT_GE(r.ambiguous_motions.size(), 2u);
  // Both explain the points; exactly one of them is the camera's motion.
  EXPECT_GT(r.ambiguous_motions[0].triangulated_count, 0.9 * v.scene.points.size());
  EXPECT_GT(r.ambiguous_motions[1].triangulated_count, 0.75 * r.ambiguous_motions[0].triangulated_count);
  EXPECT_NE(is_motion(r.ambiguous_motions[0]), is_motion(r.ambiguous_motions[1]));
  // The rivals are the same motions, best first, for the other model to be judged by.
  ASSERT_GE(r.rivals.size(), 2u);
  EXPECT_LT(rotation_error_deg(r.rivals[0].R21, r.ambiguous_motions[0].R21), 1e-9);
  EXPECT_LT(direction_error_deg(r.rivals[0].t21, r.ambiguous_motions[0].t21), 1e-9);
  EXPECT_LT(direction_error_deg(r.rivals[1].t21, r.ambiguous_motions[1].t21), 1e-9);
}

// The fundamental matrix, tried when the homography is ambiguous, is
// degenerate on a plane and may land on either motion; it is taken only when
// it sides with the homography's best one (nearest_rival() == 0).
TEST(TwoView, TheOtherModelIsJudgedByTheRivalItIsNearest) {
  const PlaneViews v = oblique_plane(kR31, kT31);
  const TwoViewResult r = reconstruct_two_view(v.scene.x1, v.scene.x2, v.scene.K, TwoViewParams{});
  ASSERT_GE(r.rivals.size(), 2u) << to_string(r.failure);
  const Eigen::Vector3d best = r.rivals[0].t21, twin = r.rivals[1].t21;
  ASSERT_GT(direction_error_deg(best, twin), 30.0);  // a plane's two motions are far apart
  // 15 deg off the best motion, towards the twin: still the best's side.
  const Eigen::Vector3d axis = best.cross(twin).normalized();
  EXPECT_EQ(nearest_rival(r.rivals, Eigen::AngleAxisd(15 * M_PI / 180, axis) * best), 0);
  EXPECT_EQ(nearest_rival(r.rivals, Eigen::AngleAxisd(-15 * M_PI / 180, axis) * best), 0);
  // Near the twin (the dark-water start that went wrong was 4 deg from it).
  EXPECT_EQ(nearest_rival(r.rivals, Eigen::AngleAxisd(4 * M_PI / 180, axis) * twin), 1);
  EXPECT_EQ(nearest_rival(r.rivals, 2.5 * twin), 1);  // by direction, not length
  EXPECT_EQ(nearest_rival({}, best), -1);
}

TEST(TwoView, AThirdViewTellsAPlanesTwoMotionsApart) {
  const PlaneViews v = oblique_plane(kR31, kT31);
  const TwoViewResult r = reconstruct_two_view(v.scene.x1, v.scene.x2, v.scene.K, TwoViewParams{});
  ASSERT_GE(r.ambiguous_motions.size(), 2u) << to_string(r.failure);
  const std::vector<double> seen(v.x3.size(), 1.0);
  const ThirdViewChoice choice = choose_by_third_view(r, v.x3, seen, v.scene.K, TwoViewParams{});
  ASSERT_GE(choice.motion, 0) << "support " << choice.support[0] << " / " << choice.support[1];
  EXPECT_TRUE(is_motion(r.ambiguous_motions[choice.motion]));
  EXPECT_GT(choice.support[choice.motion], 0.9 * v.x3.size());
  EXPECT_LT(choice.support[1 - choice.motion], 0.5 * choice.support[choice.motion]);
}

TEST(TwoView, AThirdViewWithoutBaselineOrPointsDecidesNothing) {
  // Camera 1 itself: both motions' points were triangulated from it.
  const PlaneViews same = oblique_plane(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  const TwoViewResult r = reconstruct_two_view(same.scene.x1, same.scene.x2, same.scene.K, TwoViewParams{});
  ASSERT_GE(r.ambiguous_motions.size(), 2u) << to_string(r.failure);
  const std::vector<double> seen(same.x3.size(), 1.0), unseen(same.x3.size(), 0.0);
  EXPECT_EQ(choose_by_third_view(r, same.x3, seen, same.scene.K, TwoViewParams{}).motion, -1);
  const PlaneViews v = oblique_plane(kR31, kT31);
  EXPECT_EQ(choose_by_third_view(r, v.x3, unseen, v.scene.K, TwoViewParams{}).motion, -1);
}

// Matches from pyramid level 3 (scale 1.73) are placed to about 1.7 px.
// Judged as level-0 matches (sigma 1 px) too many fail the models' and the
// triangulation's checks; weighed by their level they give the motion.
TEST(TwoView, CoarseLevelMatchesAreJudgedByTheirLevelsSigma) {
  const Scene s = make_scene(kR21, kT21, false, 1.7, 12);
  const TwoViewResult as_level0 = reconstruct_two_view(s.x1, s.x2, s.K, TwoViewParams{});
  const std::vector<double> level3(s.x1.size(), std::pow(1.2, 6));  // sigma^2 = scale^2
  const TwoViewResult weighed = reconstruct_two_view(s.x1, s.x2, s.K, TwoViewParams{}, level3);
  ASSERT_TRUE(weighed.ok) << to_string(weighed.failure);
  EXPECT_LT(rotation_error_deg(weighed.R21, kR21), 1.0);
  EXPECT_LT(direction_error_deg(weighed.t21, kT21), 5.0);
  EXPECT_GT(weighed.triangulated_count, 200);
  EXPECT_LT(as_level0.ok ? as_level0.triangulated_count : 0, 0.8 * weighed.triangulated_count);
  // A scale per correspondence or none: anything else is a caller's mistake.
  EXPECT_THROW(reconstruct_two_view(s.x1, s.x2, s.K, TwoViewParams{}, {1.0, 1.0}), std::invalid_argument);
}

TEST(Triangulation, RecoversAKnownPoint) {
  const Eigen::Matrix3d K = test_K();
  const Eigen::Vector3d X(0.3, -0.2, 4.0);
  Eigen::Matrix<double, 3, 4> P1 = Eigen::Matrix<double, 3, 4>::Zero(), P2;
  P1.leftCols<3>() = K;
  P2.leftCols<3>() = K * kR21;
  P2.col(3) = K * kT21;
  const auto p = triangulate(P1, P2, project(K, X), project(K, kR21 * X + kT21));
  ASSERT_TRUE(p.has_value());
  EXPECT_LT((*p - X).norm(), 1e-9);
  // Identical rays (no baseline): a point at infinity is refused or far off, never NaN.
  Eigen::Matrix<double, 3, 4> same = P1;
  const auto q = triangulate(P1, same, project(K, X), project(K, X));
  if (q) {
    EXPECT_TRUE(q->allFinite());
  }
}

}  // namespace
}  // namespace aie::slam
