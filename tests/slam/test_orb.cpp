#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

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
