#include "aie/slam/module/initializer.hpp"

#include "aie/slam/feature/orb_matcher.hpp"

namespace aie::slam {

void MonocularInitializer::set_reference(const Frame& frame) {
  reference_ = frame;
  prev_matched_ = frame.features->undistorted;
  has_reference_ = true;
}

MonocularInitializer::Attempt MonocularInitializer::try_initialize(const Frame& current, uint64_t seed) {
  Attempt attempt;
  attempt.matches = search_for_initialization(reference_, current, prev_matched_, attempt.matches12, 100.0);
  if (attempt.matches < config_.init_min_matches) {
    attempt.failure = InitFailure::TooFewMatches;
    return attempt;
  }
  std::vector<Eigen::Vector2d> x1, x2;
  std::vector<int> index;
  for (size_t i = 0; i < attempt.matches12.size(); ++i) {
    if (attempt.matches12[i] < 0) continue;
    x1.push_back(reference_.features->undistorted[i]);
    x2.push_back(current.features->undistorted[attempt.matches12[i]]);
    index.push_back(static_cast<int>(i));
  }
  TwoViewParams params;
  params.ransac_iterations = config_.init_ransac_iterations;
  params.min_parallax_deg = config_.init_min_parallax_deg;
  params.min_triangulated = config_.init_min_triangulated;
  params.seed = seed;
  TwoViewResult r = reconstruct_two_view(x1, x2, current.camera->K, params);
  attempt.ok = r.ok;
  attempt.failure = r.failure;
  // Re-index the points by reference keypoint.
  TwoViewResult by_keypoint = r;
  by_keypoint.points.assign(attempt.matches12.size(), Eigen::Vector3d::Zero());
  by_keypoint.triangulated.assign(attempt.matches12.size(), false);
  if (r.ok)
    for (size_t k = 0; k < index.size(); ++k) {
      by_keypoint.points[index[k]] = r.points[k];
      by_keypoint.triangulated[index[k]] = r.triangulated[k];
    }
  attempt.geometry = std::move(by_keypoint);
  return attempt;
}

}  // namespace aie::slam
