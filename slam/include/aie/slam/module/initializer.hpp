// Monocular initialisation: keeps a reference frame, matches later frames to
// it and tries the two-view reconstruction.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "aie/slam/config.hpp"
#include "aie/slam/data/frame.hpp"
#include "aie/slam/geometry/two_view.hpp"

namespace aie::slam {

class MonocularInitializer {
 public:
  explicit MonocularInitializer(const Config& config) : config_(config) {}
  bool has_reference() const { return has_reference_; }
  const Frame& reference() const { return reference_; }
  Frame& reference() { return reference_; }
  void set_reference(const Frame& frame);
  void reset() {
    has_reference_ = false;
    has_previous_ = false;
  }

  struct Attempt {
    bool ok = false;
    InitFailure failure = InitFailure::TooFewMatches;
    std::vector<int> matches12;  // reference keypoint -> current keypoint, -1 none
    TwoViewResult geometry;      // points indexed by reference keypoint
    int matches = 0;
    bool all_levels = false;     // level 0 had too few matches; these are over every level
    ThirdViewChoice third_view;  // an ambiguous reconstruction's two best motions in the last frame
    double min_parallax_deg = 0; // the least parallax this pair needed
  };
  // Matches `current` to the reference and tries to reconstruct.
  Attempt try_initialize(const Frame& current, uint64_t seed);
  // The least parallax of a start from the reference and `current`:
  // Config::init_min_parallax_deg_enhanced when either frame was enhanced.
  double min_parallax_deg(const Frame& current) const;

 private:
  Config config_;
  bool has_reference_ = false;
  Frame reference_;
  std::vector<Eigen::Vector2d> prev_matched_;
  // The last frame matched to the reference: the third view that decides
  // between the motions of an ambiguous two-view reconstruction.
  bool has_previous_ = false;
  Frame previous_;
  std::vector<int> previous_matches_;  // reference keypoint -> previous_'s keypoint, -1 none
};

}  // namespace aie::slam
