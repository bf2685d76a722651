#include "aie/slam/module/relocalizer.hpp"

#include <algorithm>
#include <opencv2/calib3d.hpp>

#include "aie/slam/data/keyframe.hpp"
#include "aie/slam/feature/orb_matcher.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"

namespace aie::slam {

namespace {

// ORB-SLAM's figures: BoW matches worth a PnP, RANSAC inliers worth an
// optimisation, and the two guided searches (window px, Hamming distance).
constexpr int kMinBowMatches = 15;
constexpr int kMinPnpInliers = 10;
constexpr int kPnpIterations = 300;
// The chi-square 95% bound of a level-2 keypoint (sigma 1.44 px): one
// threshold for every level, as OpenCV's RANSAC takes a single one.
constexpr double kPnpReprojectionPx = 3.5;

void clear_matches(Frame& frame) {
  std::fill(frame.map_points.begin(), frame.map_points.end(), nullptr);
  std::fill(frame.outlier.begin(), frame.outlier.end(), false);
}

}  // namespace

std::vector<KeyFrameDatabase::Candidate> Relocalizer::candidates(Frame& frame) const {
  if (static_cast<int>(frame.size()) < kMinFeatures || database_.size() == 0) return {};
  if (!frame.words) frame.words = compute_words(vocabulary_, frame.features->descriptors);
  return database_.relocalisation_candidates(frame.words->bow);
}

Relocalizer::Attempt Relocalizer::try_candidate(Frame& frame, const KeyFrameDatabase::Candidate& candidate) const {
  Attempt a;
  frame.map_points.assign(frame.size(), nullptr);
  frame.outlier.assign(frame.size(), false);
  const KeyFrame& kf = *candidate.keyframe;
  if (kf.bad || !candidate.words) return a;
  a.bow_matches = search_by_bow(kf, candidate.words->direct, frame);
  if (a.bow_matches < kMinBowMatches) {
    clear_matches(frame);
    return a;
  }
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  std::vector<int> keypoint;
  for (size_t i = 0; i < frame.size(); ++i) {
    const auto& mp = frame.map_points[i];
    if (!mp) continue;
    object.emplace_back(mp->position.x(), mp->position.y(), mp->position.z());
    const Eigen::Vector2d& px = frame.features->undistorted[i];
    image.emplace_back(px.x(), px.y());
    keypoint.push_back(static_cast<int>(i));
  }
  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = frame.camera->K(r, c);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  bool solved = false;
  try {
    solved = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, kPnpIterations, kPnpReprojectionPx,
                                0.99, inliers, cv::SOLVEPNP_EPNP);
  } catch (const cv::Exception&) {
    solved = false;  // a degenerate sample set: this candidate gives no pose
  }
  a.pnp_inliers = solved ? static_cast<int>(inliers.size()) : 0;
  if (a.pnp_inliers < kMinPnpInliers) {
    clear_matches(frame);
    return a;
  }
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R.at<double>(r, c);
    T.translation()(r) = tvec.at<double>(r);
  }
  frame.T_cw = T;
  // Only the RANSAC inliers go on to the optimisation.
  std::vector<bool> keep(frame.size(), false);
  for (int i : inliers) keep[keypoint[i]] = true;
  for (size_t i = 0; i < frame.size(); ++i)
    if (!keep[i]) frame.map_points[i].reset();

  int good = optimize_pose(frame);
  if (good < kMinPnpInliers) {
    clear_matches(frame);
    return a;
  }
  discard_outliers(frame);
  if (good < min_inliers_) {
    const int added = search_by_projection(frame, kf, 10, kMatchThresholdHigh);
    if (good + added >= min_inliers_) {
      good = optimize_pose(frame);
      discard_outliers(frame);
      // Close: a narrower, stricter search at the better pose.
      if (good > 30 && good < min_inliers_) {
        const int more = search_by_projection(frame, kf, 3, 64);
        if (good + more >= min_inliers_) {
          good = optimize_pose(frame);
          discard_outliers(frame);
        }
      }
    }
  }
  a.inliers = good;
  a.accepted = good >= min_inliers_;
  if (!a.accepted) clear_matches(frame);
  return a;
}

}  // namespace aie::slam
