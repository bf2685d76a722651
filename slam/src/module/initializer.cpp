#include "aie/slam/module/initializer.hpp"

#include "aie/slam/feature/orb_matcher.hpp"

namespace aie::slam {

void MonocularInitializer::set_reference(const Frame& frame) {
  reference_ = frame;
  prev_matched_ = frame.features->undistorted;
  has_reference_ = true;
  has_previous_ = false;
}

namespace {
constexpr double kSearchWindowPx = 100.0;  // around each keypoint's last matched position (ORB-SLAM's)
constexpr double kRatio = 0.9;
}  // namespace

double MonocularInitializer::min_parallax_deg(const Frame& current) const {
  const bool enhanced = current.enhanced || (has_reference_ && reference_.enhanced);
  return enhanced && config_.init_min_parallax_deg_enhanced > 0 ? config_.init_min_parallax_deg_enhanced
                                                                : config_.init_min_parallax_deg;
}

MonocularInitializer::Attempt MonocularInitializer::try_initialize(const Frame& current, uint64_t seed) {
  Attempt attempt;
  // The level-0 search moves prev_matched_; the fallback starts from where it was.
  std::vector<Eigen::Vector2d> prev_all_levels;
  if (config_.init_all_levels_fallback) prev_all_levels = prev_matched_;
  attempt.matches =
      search_for_initialization(reference_, current, prev_matched_, attempt.matches12, kSearchWindowPx, kRatio);
  if (attempt.matches < config_.init_min_matches && config_.init_all_levels_fallback) {
    // Dark or turbid water: the finest level's corners are the noisiest and
    // repeat least; the coarser levels' are smoothed by the downscaling.
    std::vector<int> matches12;
    const int n = search_for_initialization(reference_, current, prev_all_levels, matches12, kSearchWindowPx, kRatio,
                                            true, current.pyramid->levels - 1);
    if (n > attempt.matches) {
      attempt.matches = n;
      attempt.matches12 = std::move(matches12);
      prev_matched_ = std::move(prev_all_levels);
      attempt.all_levels = true;
    }
  }
  if (attempt.matches < config_.init_min_matches) {
    attempt.failure = InitFailure::TooFewMatches;
    return attempt;
  }
  std::vector<Eigen::Vector2d> x1, x2;
  std::vector<int> index;
  std::vector<double> sigma_scale2;  // the coarser of the two keypoints' levels
  for (size_t i = 0; i < attempt.matches12.size(); ++i) {
    const int j = attempt.matches12[i];
    if (j < 0) continue;
    x1.push_back(reference_.features->undistorted[i]);
    x2.push_back(current.features->undistorted[j]);
    index.push_back(static_cast<int>(i));
    const int level = std::max(reference_.features->keypoints[i].octave, current.features->keypoints[j].octave);
    sigma_scale2.push_back(current.pyramid->sigma2[level]);
  }
  TwoViewParams params;
  params.ransac_iterations = config_.init_ransac_iterations;
  params.min_parallax_deg = attempt.min_parallax_deg = min_parallax_deg(current);
  params.min_triangulated = config_.init_min_triangulated;
  params.seed = seed;
  TwoViewResult r = reconstruct_two_view(x1, x2, current.camera->K, params, sigma_scale2);
  if (r.failure == InitFailure::Ambiguous && r.ambiguous_motions.size() >= 2 && has_previous_) {
    // The last frame matched to the reference is the third view.
    std::vector<Eigen::Vector2d> x3(index.size(), Eigen::Vector2d::Zero());
    std::vector<double> inv_sigma2(index.size(), 0.0);
    for (size_t k = 0; k < index.size(); ++k) {
      const int j = previous_matches_[index[k]];
      if (j < 0) continue;
      x3[k] = previous_.features->undistorted[j];
      inv_sigma2[k] = previous_.pyramid->inv_sigma2[previous_.features->keypoints[j].octave];
    }
    const ThirdViewChoice choice = choose_by_third_view(r, x3, inv_sigma2, current.camera->K, params);
    attempt.third_view = choice;
    if (choice.motion >= 0) {
      set_motion(r, r.ambiguous_motions[choice.motion]);
      r.ok = true;
      r.failure = TwoViewResult{}.failure;
    }
  }
  previous_ = current;
  previous_matches_ = attempt.matches12;
  has_previous_ = true;
  attempt.ok = r.ok;
  attempt.failure = r.failure;
  // Re-index the points by reference keypoint.
  TwoViewResult by_keypoint = r;
  by_keypoint.ambiguous_motions.clear();  // indexed by correspondence, not by keypoint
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
