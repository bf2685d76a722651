#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "aie/slam/data/camera_geometry.hpp"
#include "aie/slam/data/frame.hpp"
#include "aie/slam/feature/orb_extractor.hpp"
#include "aie/slam/feature/orb_matcher.hpp"
#include "synthetic_scene.hpp"

namespace aie::slam {
namespace {

cv::Mat room_image() {
  static const cv::Mat image = [] {
    test::SyntheticRoom room(8, 8, 3, 7);
    return room.render(test::test_camera(), test::circle_trajectory(1, 20, 1.0, 20.0)[0].T_world_cam);
  }();
  return image;
}

TEST(OrbExtractor, ExtractsTheRequestedNumberSpreadOverTheImage) {
  OrbExtractor extractor(OrbParams{});
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  extractor.extract(room_image(), kps, desc);
  EXPECT_GE(kps.size(), 900u);
  EXPECT_LE(kps.size(), 1000u);
  EXPECT_EQ(desc.rows, static_cast<int>(kps.size()));
  EXPECT_EQ(desc.cols, 32);
  // Every cell of a 4x4 grid gets a share: the quadtree spreads features.
  int cells[16] = {0};
  for (const auto& kp : kps) ++cells[std::min(3, static_cast<int>(kp.pt.y / 120)) * 4 + std::min(3, static_cast<int>(kp.pt.x / 160))];
  for (int c : cells) EXPECT_GE(c, 15);  // mean 62; clustering would leave cells empty
  // Levels follow the geometric share: level 0 has the most.
  int level0 = 0, level7 = 0;
  for (const auto& kp : kps) {
    level0 += kp.octave == 0;
    level7 += kp.octave == 7;
  }
  EXPECT_GT(level0, level7);
  EXPECT_GT(level7, 0);
}

TEST(OrbExtractor, IsDeterministic) {
  OrbExtractor extractor(OrbParams{});
  std::vector<cv::KeyPoint> a, b;
  cv::Mat da, db;
  extractor.extract(room_image(), a, da);
  extractor.extract(room_image(), b, db);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(cv::norm(da, db, cv::NORM_HAMMING), 0);
}

TEST(OrbExtractor, DescriptorsSurviveAnInPlaneRotation) {
  OrbExtractor extractor(OrbParams{});
  const cv::Mat image = room_image();
  const cv::Point2f center(image.cols / 2.0f, image.rows / 2.0f);
  const cv::Mat rot = cv::getRotationMatrix2D(center, 30.0, 1.0);
  cv::Mat rotated;
  cv::warpAffine(image, rotated, rot, image.size());
  std::vector<cv::KeyPoint> a, b;
  cv::Mat da, db;
  extractor.extract(image, a, da);
  extractor.extract(rotated, b, db);
  int tried = 0, correct = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const cv::Point2f p = a[i].pt;
    const cv::Point2f q(static_cast<float>(rot.at<double>(0, 0) * p.x + rot.at<double>(0, 1) * p.y + rot.at<double>(0, 2)),
                        static_cast<float>(rot.at<double>(1, 0) * p.x + rot.at<double>(1, 1) * p.y + rot.at<double>(1, 2)));
    if ((q - center).dot(q - center) > 180.0f * 180.0f) continue;  // stays inside the rotated view
    int best = 256, best_j = -1;
    for (size_t j = 0; j < b.size(); ++j) {
      const int d = descriptor_distance(da.row(static_cast<int>(i)), db.row(static_cast<int>(j)));
      if (d < best) {
        best = d;
        best_j = static_cast<int>(j);
      }
    }
    ++tried;
    if (best <= kMatchThresholdHigh && cv::norm(b[best_j].pt - q) < 4.0 * (1 << b[best_j].octave)) ++correct;
  }
  ASSERT_GT(tried, 100);
  EXPECT_GT(static_cast<double>(correct) / tried, 0.5) << correct << " of " << tried;
}

TEST(OrbExtractor, RejectsBadInput) {
  OrbParams bad;
  bad.features = 0;
  EXPECT_THROW(OrbExtractor{bad}, std::invalid_argument);
  OrbParams fast;
  fast.min_fast = 30;
  EXPECT_THROW(OrbExtractor{fast}, std::invalid_argument);
  OrbExtractor extractor(OrbParams{});
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  EXPECT_THROW(extractor.extract(cv::Mat(), kps, desc), std::invalid_argument);
  EXPECT_THROW(extractor.extract(cv::Mat(100, 100, CV_8UC3), kps, desc), std::invalid_argument);
}

TEST(Quadtree, KeepsIsolatedCornersNextToADenseCluster) {
  std::vector<cv::KeyPoint> candidates;
  for (int i = 0; i < 1000; ++i) candidates.emplace_back(cv::Point2f(10.0f + (i % 40) * 0.5f, 10.0f + (i / 40) * 0.5f), 7.f, -1.f, 100.0f);
  for (int i = 0; i < 50; ++i) candidates.emplace_back(cv::Point2f(100.0f + (i % 10) * 50.0f, 100.0f + (i / 10) * 60.0f), 7.f, -1.f, 1.0f);
  const auto kept = quadtree_distribute(candidates, 0, 640, 0, 480, 100);
  EXPECT_LE(kept.size(), 100u);
  int isolated = 0;
  for (const auto& kp : kept) isolated += kp.pt.x >= 100.0f;
  EXPECT_GE(isolated, 45);  // strongest-first selection would keep none of them
}

// A frame as the SLAM core builds one from a gray image (no distortion).
Frame frame_from(const cv::Mat& gray, const OrbExtractor& extractor, const std::shared_ptr<const CameraGeometry>& camera,
                 const std::shared_ptr<const ScalePyramid>& pyramid) {
  auto features = std::make_shared<Features>();
  extractor.extract(gray, features->keypoints, features->descriptors);
  for (const auto& kp : features->keypoints) features->undistorted.emplace_back(kp.pt.x, kp.pt.y);
  features->grid.build(features->undistorted, *camera);
  Frame f;
  f.camera = camera;
  f.pyramid = pyramid;
  f.features = features;
  return f;
}

// Dark water: the room at a twelfth of its brightness with sensor noise, and
// the same view moved by (4, 3) px with noise of its own. Level 0's corners
// are mostly noise and few pass the ratio test; the coarser levels, smoothed
// by the downscaling, repeat, and their matches are right.
TEST(Matcher, InitialisationMatchesTheCoarserLevelsWhereLevelZeroIsNoise) {
  const cv::Mat room = room_image();
  cv::Mat moved;
  cv::warpAffine(room, moved, cv::Mat_<double>({2, 3}, {1, 0, 4, 0, 1, 3}), room.size(), cv::INTER_LINEAR,
                 cv::BORDER_REFLECT_101);
  auto dark = [](const cv::Mat& image, unsigned seed) {
    cv::Mat f, noise(image.size(), CV_32F);
    image.convertTo(f, CV_32F, 1.0 / 12.0, 4.0);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 5.0);
    cv::Mat out;
    cv::Mat(f + noise).convertTo(out, CV_8U);
    return out;
  };
  OrbParams params;
  params.features = 5000;
  const OrbExtractor extractor(params);
  const auto camera = std::make_shared<const CameraGeometry>(test::test_camera());
  const auto pyramid = std::make_shared<const ScalePyramid>(params.levels, params.scale_factor);
  const Frame a = frame_from(dark(room, 1), extractor, camera, pyramid);
  const Frame b = frame_from(dark(moved, 2), extractor, camera, pyramid);
  std::vector<Eigen::Vector2d> prev0 = a.features->undistorted, prev_all = prev0;
  std::vector<int> m0, m_all;
  const int level0 = search_for_initialization(a, b, prev0, m0, 100.0);
  const int all = search_for_initialization(a, b, prev_all, m_all, 100.0, 0.9, true, params.levels - 1);
  // Right: where the shift puts it, within two sigmas of its level.
  auto right = [&](const std::vector<int>& m) {
    int n = 0;
    for (size_t i = 0; i < m.size(); ++i) {
      if (m[i] < 0) continue;
      const int level = a.features->keypoints[i].octave;
      const Eigen::Vector2d shift = b.features->undistorted[m[i]] - a.features->undistorted[i];
      n += (shift - Eigen::Vector2d(4, 3)).norm() < 2.0 * pyramid->scale[level];
      EXPECT_LE(std::abs(b.features->keypoints[m[i]].octave - level), 1);
    }
    return n;
  };
  EXPECT_LT(level0, 100);  // below the initialiser's minimum
  const int right_all = right(m_all);
  EXPECT_GE(right_all, 4 * right(m0));
  EXPECT_GE(right_all, 300);
  EXPECT_GE(right_all, 0.6 * all);  // a share RANSAC copes with
  // Level 0 alone: level-0 keypoints only, to level 0.
  for (size_t i = 0; i < m0.size(); ++i)
    if (m0[i] >= 0) {
      EXPECT_EQ(a.features->keypoints[i].octave, 0);
      EXPECT_EQ(b.features->keypoints[m0[i]].octave, 0);
    }
}

TEST(Matcher, RotationConsistencyDropsTheMinority) {
  std::vector<float> diffs;
  for (int i = 0; i < 60; ++i) diffs.push_back(10.0f);
  for (int i = 0; i < 3; ++i) diffs.push_back(200.0f);
  diffs.push_back(-1.0f);
  const auto drop = rotation_consistency_outliers(diffs);
  EXPECT_EQ(drop, (std::vector<int>{60, 61, 62}));
}

}  // namespace
}  // namespace aie::slam
