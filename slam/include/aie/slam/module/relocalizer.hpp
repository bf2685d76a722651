// Relocalisation of a lost frame against the keyframe database (ORB-SLAM's
// procedure): the database's candidates over every map, bag-of-words matches
// to each candidate's points, PnP with RANSAC (OpenCV's EPnP), the pose-only
// optimisation, then a guided projection search for more matches; a pose is
// accepted with min_inliers inliers after the search.
#pragma once

#include <vector>

#include "aie/place/vocabulary.hpp"
#include "aie/slam/data/frame.hpp"
#include "aie/slam/data/keyframe_database.hpp"
#include "aie/slam/data/map_lock.hpp"

namespace aie::slam {

class Relocalizer {
 public:
  // What one candidate gave, for the log and the tests.
  struct Attempt {
    int bow_matches = 0;
    int pnp_inliers = 0;
    int inliers = 0;  // after the optimisation and the guided search
    bool accepted = false;
  };

  Relocalizer(const aie::place::Vocabulary& vocabulary, const KeyFrameDatabase& database, int min_inliers)
      : vocabulary_(vocabulary), database_(database), min_inliers_(min_inliers) {}

  // Fewer keypoints than this (a black or washed-out frame) are not worth a query.
  static constexpr int kMinFeatures = 50;

  // Computes the frame's words (once) and queries the database. Takes the
  // candidates' map mutexes, so the caller holds none.
  std::vector<KeyFrameDatabase::Candidate> candidates(Frame& frame) const AIE_EXCLUDES(map_data);
  // Tries one candidate. Accepted: frame.T_cw is the pose and
  // frame.map_points its inlier matches (outliers cleared). Refused: the
  // frame's matches are cleared. The caller holds the candidate's map mutex.
  Attempt try_candidate(Frame& frame, const KeyFrameDatabase::Candidate& candidate) const AIE_REQUIRES(map_data);

 private:
  const aie::place::Vocabulary& vocabulary_;
  const KeyFrameDatabase& database_;
  int min_inliers_;
};

}  // namespace aie::slam
