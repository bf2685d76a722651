// Sim(3) estimation (Horn's closed form in RANSAC, the Ceres refinement) and
// the Sim(3) pose graph of loop closing, on known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "aie/slam/geometry/sim3.hpp"
#include "aie/slam/optimize/pose_graph.hpp"
#include "aie/slam/optimize/sim3_refinement.hpp"
#include "synthetic_scene.hpp"

namespace aie::slam {
namespace {

double rotation_error_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() * 180.0 / M_PI;
}

Sim3 known_similarity() {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(25.0 * M_PI / 180.0, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  return Sim3(1.3, R, Eigen::Vector3d(0.4, -0.2, 0.9));
}

TEST(HornSim3, RecoversAnExactSimilarityFromThreePoints) {
  const Sim3 S = known_similarity();
  const std::vector<Eigen::Vector3d> p2 = {{0, 0, 3}, {1, 0.2, 4}, {-0.5, 1, 5}};
  std::vector<Eigen::Vector3d> p1;
  for (const auto& p : p2) p1.push_back(S * p);
  Sim3 est;
  ASSERT_TRUE(horn_sim3(p1, p2, est));
  EXPECT_NEAR(est.s, S.s, 1e-9);
  EXPECT_LT(rotation_error_deg(est.R, S.R), 1e-6);
  EXPECT_LT((est.t - S.t).norm(), 1e-9);
}

TEST(HornSim3, RefusesCollinearPoints) {
  const std::vector<Eigen::Vector3d> p = {{0, 0, 1}, {0, 0, 2}, {0, 0, 3}, {0, 0, 5}};
  Sim3 est;
  EXPECT_FALSE(horn_sim3(p, p, est));
}

// Points seen by two cameras related by a known similarity, with pixel and
// depth noise, and a third of the matches replaced by wrong ones.
struct NoisyMatches {
  std::vector<Sim3Match> matches;
  std::vector<bool> outlier;
};

NoisyMatches noisy_matches(const Sim3& S12, const CameraGeometry& cam, int n, double outlier_share, unsigned seed,
                           double depth_noise = 0.01) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), depth(2, 6), coin(0, 1);
  std::normal_distribution<double> px_noise(0, 1.0), rel_noise(0, depth_noise);
  NoisyMatches out;
  while (static_cast<int>(out.matches.size()) < n) {
    const double z = depth(rng);
    const Eigen::Vector3d p2(u(rng) * 0.6 * z, u(rng) * 0.45 * z, z);
    const Eigen::Vector3d p1 = S12 * p2;
    if (p1.z() < 0.5 || !cam.in_image(cam.project(p1)) || !cam.in_image(cam.project(p2))) continue;
    Sim3Match m;
    m.x1 = cam.project(p1) + Eigen::Vector2d(px_noise(rng), px_noise(rng));
    m.x2 = cam.project(p2) + Eigen::Vector2d(px_noise(rng), px_noise(rng));
    // Triangulated points err mostly along the ray, by about 1% of depth.
    m.p1 = p1 * (1 + rel_noise(rng));
    m.p2 = p2 * (1 + rel_noise(rng));
    const bool wrong = coin(rng) < outlier_share;
    if (wrong) {
      const double z1 = depth(rng);
      m.p1 = Eigen::Vector3d(u(rng) * 0.6 * z1, u(rng) * 0.45 * z1, z1);
      m.x1 = cam.project(m.p1);
    }
    out.matches.push_back(m);
    out.outlier.push_back(wrong);
  }
  return out;
}

TEST(Sim3Ransac, RecoversAKnownSimilarityFromNoisyMatchesWithOutliers) {
  const CameraGeometry cam(test::test_camera());
  const Sim3 S = known_similarity();
  const NoisyMatches data = noisy_matches(S, cam, 150, 0.35, 7);
  Sim3RansacParams params;
  params.seed = 3;
  const Sim3Estimate est = estimate_sim3_ransac(data.matches, cam, cam, params);
  ASSERT_TRUE(est.ok);
  int outliers_taken = 0, inliers_missed = 0, true_inliers = 0;
  for (size_t i = 0; i < data.matches.size(); ++i) {
    if (data.outlier[i]) {
      outliers_taken += est.inlier[i];
    } else {
      ++true_inliers;
      inliers_missed += !est.inlier[i];
    }
  }
  EXPECT_EQ(outliers_taken, 0);
  // Depth noise moves a point across the other image: some true matches fall out.
  EXPECT_LT(inliers_missed, true_inliers * 3 / 10);
  // The closed form fits the noisy 3-D points; the refinement fits the pixels.
  Sim3 refined = est.S12;
  std::vector<bool> inlier = est.inlier;
  const int kept = refine_sim3(data.matches, inlier, refined, cam, cam);
  EXPECT_GE(kept, est.inliers * 9 / 10);
  EXPECT_NEAR(refined.s, S.s, 0.02 * S.s);
  EXPECT_LT(rotation_error_deg(refined.R, S.R), 0.5);
  EXPECT_LT((refined.t - S.t).norm(), 0.05);
  for (size_t i = 0; i < data.matches.size(); ++i) {
    if (data.outlier[i]) {
      EXPECT_FALSE(inlier[i]) << i;
    }
  }
}

// Points triangulated in dark or turbid water err by a few per cent of their
// depth, so the hypothesis of RANSAC's best three points explains only part
// of the matches that agree with the truth, and how much depends on the
// seed: a true loop was found or missed by the seed alone. Polished in pixels
// (LO-RANSAC), every seed must reach the loop detector's 20 inliers.
TEST(Sim3Ransac, APolishedEstimateDoesNotDependOnTheSeed) {
  const CameraGeometry cam(test::test_camera());
  const Sim3 S = known_similarity();
  int raw_short = 0, polished_short = 0, outliers_taken = 0, runs = 0;
  for (unsigned data_seed : {101u, 102u}) {
    const NoisyMatches data = noisy_matches(S, cam, 60, 0.4, data_seed, 0.03);
    for (uint64_t seed = 1; seed <= 25; ++seed) {
      Sim3RansacParams params;
      params.seed = seed;
      Sim3Estimate est = estimate_sim3_ransac(data.matches, cam, cam, params);
      const int raw = est.inliers;
      raw_short += raw < 20;
      ASSERT_GE(raw, 6) << "data " << data_seed << " seed " << seed;
      EXPECT_GE(polish_sim3(data.matches, est, cam, cam), raw);  // never loses a match
      polished_short += est.inliers < 20;
      for (size_t i = 0; i < data.matches.size(); ++i) outliers_taken += data.outlier[i] && est.inlier[i];
      ++runs;
    }
  }
  EXPECT_GT(raw_short, 0);  // the case this is about: RANSAC alone falls short for some seeds
  EXPECT_EQ(polished_short, 0) << "of " << runs << " runs (RANSAC alone: " << raw_short << ")";
  EXPECT_LE(outliers_taken, runs / 5);
}

// Polishing a hypothesis of random matches finds no structure in them.
TEST(Sim3Ransac, PolishingRandomMatchesGivesNoLoop) {
  const CameraGeometry cam(test::test_camera());
  const NoisyMatches data = noisy_matches(known_similarity(), cam, 100, 1.0, 13);
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    Sim3RansacParams params;
    params.seed = seed;
    Sim3Estimate est = estimate_sim3_ransac(data.matches, cam, cam, params);
    polish_sim3(data.matches, est, cam, cam);
    EXPECT_LT(est.inliers, 20) << "seed " << seed;
  }
}

TEST(Sim3Ransac, IsTheSameForTheSameSeed) {
  const CameraGeometry cam(test::test_camera());
  const NoisyMatches data = noisy_matches(known_similarity(), cam, 80, 0.4, 11);
  Sim3RansacParams params;
  params.seed = 5;
  const Sim3Estimate a = estimate_sim3_ransac(data.matches, cam, cam, params);
  const Sim3Estimate b = estimate_sim3_ransac(data.matches, cam, cam, params);
  EXPECT_EQ(a.inlier, b.inlier);
  EXPECT_EQ(a.S12.t, b.S12.t);
}

TEST(Sim3Ransac, FindsNothingInRandomMatches) {
  const CameraGeometry cam(test::test_camera());
  const NoisyMatches data = noisy_matches(known_similarity(), cam, 100, 1.0, 13);
  const Sim3Estimate est = estimate_sim3_ransac(data.matches, cam, cam, Sim3RansacParams());
  EXPECT_FALSE(est.ok);
}

// A circle of keyframes whose odometry drifts in scale and heading, closed by
// one loop edge measured from the truth: the optimisation must spread the
// loop's error and bring the cameras back towards the truth.
TEST(PoseGraph, ReducesAPlantedLoopError) {
  const int n = 40;
  std::vector<Sim3> truth;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
    T_wc.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T_wc.translation() = Eigen::Vector3d(2 * std::cos(a), 0, 2 * std::sin(a));
    truth.push_back(Sim3(T_wc.inverse()));
  }
  const Sim3 drift(1.015, Eigen::AngleAxisd(0.4 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                   Eigen::Vector3d(0.005, 0, 0));
  PoseGraph graph;
  graph.vertices.push_back({truth[0], true});
  for (int i = 0; i + 1 < n; ++i) {
    const Sim3 measured = drift * (truth[i + 1] * truth[i].inverse());  // S_{i+1, i}
    graph.edges.push_back({i, i + 1, measured});
    graph.vertices.push_back({measured * graph.vertices[i].S_cw, false});
  }
  graph.edges.push_back({n - 1, 0, truth[0] * truth[n - 1].inverse()});
  auto centre_rms = [&] {
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += (graph.vertices[i].S_cw.inverse().t - truth[i].inverse().t).squaredNorm();
    return std::sqrt(sum / n);
  };
  const double before = centre_rms();
  const double loop_before = edge_error(graph, graph.edges.back()).translation;
  ASSERT_GT(before, 0.1);  // the planted error is large
  ASSERT_TRUE(optimize_pose_graph(graph, 50));
  const double after = centre_rms();
  EXPECT_LT(after, before / 4) << before << " -> " << after;
  EXPECT_LT(edge_error(graph, graph.edges.back()).translation, loop_before / 10);
  EXPECT_EQ(graph.vertices[0].S_cw.t, truth[0].t);  // the fixed vertex stays
}

}  // namespace
}  // namespace aie::slam
