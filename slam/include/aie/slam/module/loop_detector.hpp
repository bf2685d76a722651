// Loop detection (ORB-SLAM's DetectLoop and ComputeSim3): a keyframe's
// candidates from the keyframe database in its own map, not covisible with it
// and scoring at least as well as its covisible neighbours; a candidate is
// taken once its covisibility group has been a candidate for consecutive
// keyframes; then a Sim(3) from bag-of-words matches (RANSAC on Horn's closed
// form, Ceres refinement), a guided search through it, and enough matches
// with the points around the candidate. A loop is also refused when its
// correction is more than drift could explain (docs/design/0018-loop-closing.md).
// In its merge mode it looks in the other maps of the atlas instead.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <unordered_set>
#include <vector>

#include "aie/place/vocabulary.hpp"
#include "aie/slam/data/keyframe_database.hpp"
#include "aie/slam/data/map_lock.hpp"
#include "aie/slam/geometry/sim3.hpp"
#include "aie/slam/timing.hpp"

namespace aie::slam {

class KeyFrame;
class MapPoint;
class Map;

// A loop found for a keyframe: where it is in the loop keyframe's frame.
struct LoopMatch {
  std::shared_ptr<KeyFrame> loop_keyframe;
  std::shared_ptr<Map> loop_map;  // the loop keyframe's (another map's, for a merge)
  Sim3 S_cw;  // the current keyframe's corrected world->camera similarity
  // Per keypoint of the current keyframe: the loop side's point matched to it.
  std::vector<std::shared_ptr<MapPoint>> matches;
  // The points of the loop keyframe and its covisible neighbours (fused into
  // the current side by the correction).
  std::vector<std::shared_ptr<MapPoint>> loop_points;
  int sim3_inliers = 0;  // after the refinement
  int matches_total = 0;  // after the search around the loop keyframe
};

struct LoopDetectorParams {
  int min_keyframes = 10;           // in the map before a loop is looked for
  int keyframes_after_loop = 10;    // keyframes after a loop before the next
  int consistency = 3;              // consecutive keyframes a candidate group must be seen for
  int min_bow_matches = 20;         // worth a RANSAC
  // RANSAC's polished estimate needs min_ransac_inliers for the guided
  // search through it, and the refined one after that search min_sim3_inliers:
  // from noisy points RANSAC finds only part of a true loop's matches, so the
  // loop is judged once the search has found the rest.
  int min_ransac_inliers = 10;
  int min_sim3_inliers = 20;        // after the guided search and the refinement
  int min_matches = 40;             // after the search around the loop keyframe
  // The correction must be what drift could explain: its camera shift at
  // most this share of the path from the loop keyframe (or of
  // min_shift_depths median scene depths, for a short one), its rotation at
  // most max_rotation_deg and its scale within [1 / max_scale, max_scale].
  double max_shift_of_path = 0.25;
  double min_shift_depths = 0.5;
  double max_rotation_deg = 30;
  double max_scale = 2.0;
  uint64_t seed = 0;
  // Merge mode: the candidates are the keyframes of the other maps of the
  // atlas (the same checks but the drift bound, as two maps share no
  // path: docs/design/0021-map-merging.md).
  bool other_maps = false;
  // A merge must keep the camera's motion continuous where one map hands
  // over to the other in time (the one prior two maps share): each map's
  // median keyframe speed, in the merged frame, within this ratio of the
  // other's, and every step in time from a keyframe of one map to the next
  // of the other at most max_gap_speed_factor x the faster median speed x
  // the time between them, plus min_shift_depths median scene depths.
  double max_speed_ratio = 2.0;
  double max_gap_speed_factor = 2.0;
  // Merge mode, the ratio test over places (Lowe's, over where the match
  // puts the camera): the rival_keyframes keyframes most alike by words of
  // the candidate's map (outside the candidate's window) and of the current
  // keyframe's own map (outside its best neighbours) are verified by Sim(3)
  // too; one that puts the current camera elsewhere than the match does (or,
  // in its own map, than its own pose), by more than rival_shift_depths
  // median scene depths or rival_rotation_deg, is a rival place, and a merge
  // whose best rival has max_rival_ratio of its inliers or more is refused
  // as ambiguous. A repetitive scene supports several poses; a revisit, one.
  int rival_keyframes = 10;
  double rival_shift_depths = 0.25;
  double rival_rotation_deg = 15;
  double max_rival_ratio = 0.3;
};

// What the last detection did, for the log and the tests.
struct LoopDetection {
  int candidates = 0;           // from the database
  int consistent = 0;           // with enough consistency
  int best_sim3_inliers = 0;    // over the consistent candidates
  bool refused_as_implausible = false;  // geometry passed, the correction did not (merge: the motion did not)
  const char* refusal = "";             // which check refused it, when one did
  int rival_inliers = 0;                // the rival place's, when a match was tested for one
};

class LoopDetector {
 public:
  LoopDetector(const KeyFrameDatabase& database, const LoopDetectorParams& params, StepTimes& times)
      : database_(database), params_(params), times_(times) {}

  // Looks for a loop of `keyframe` (indexed in the database, in `map`), or
  // in merge mode for a place of another map. Takes the maps' mutexes as it
  // needs them, so the caller holds none.
  std::optional<LoopMatch> detect(const std::shared_ptr<Map>& map, const std::shared_ptr<KeyFrame>& keyframe)
      AIE_EXCLUDES(map_data);
  // A loop was closed at this keyframe: the next ones wait, and the groups start again.
  void loop_closed(uint64_t keyframe_id);
  const LoopDetection& last() const { return last_; }

 private:
  struct Group {
    std::set<uint64_t> keyframes;
    int consistency = 0;
  };
  struct CandidateGroup {
    const KeyFrameDatabase::Candidate* candidate = nullptr;
    Group group;
  };
  // The candidate's group (it and its covisible neighbours); skips a culled
  // one. Caller holds the candidate's map's mutex.
  void add_group(const KeyFrameDatabase::Candidate& c, std::vector<CandidateGroup>& out) const AIE_REQUIRES(map_data);
  // The candidates whose group continues one for params_.consistency
  // keyframes in a row; keeps this keyframe's groups for the next.
  std::vector<const KeyFrameDatabase::Candidate*> consistent_candidates(const std::vector<CandidateGroup>& groups);
  // A candidate's Sim(3) verified: bag-of-words matches with its covisibility
  // window, RANSAC, guided search and refinement (inliers >= min_sim3_inliers).
  struct Verified {
    std::vector<std::shared_ptr<MapPoint>> matches12;  // per current keypoint, from the words
    std::vector<std::shared_ptr<MapPoint>> guided;     // the RANSAC inliers and the guided search's
    std::vector<Sim3Match> matches;                    // of guided, as the cameras see them
    std::vector<int> keypoint;                         // each match's current keypoint
    std::vector<bool> inlier;                          // after the refinement
    Sim3 S12;
    int inliers = 0;
  };
  // `record`: into last() and the debug log. Caller holds both keyframes' maps' mutexes.
  std::optional<Verified> verify(KeyFrame& current, KeyFrame& candidate, bool record, uint64_t seed)
      AIE_REQUIRES(map_data);
  // The best-supported Sim(3) of `current` against the keyframes of `map`
  // (the rival_keyframes most alike by words, but those in `skip`) that puts
  // the camera more than `separation` from, or turned from, where S_cw does.
  struct Rival {
    int inliers = 0;
    uint64_t keyframe_id = 0;
    double shift_depths = 0;  // how far it puts the camera, in median depths
    int checked = 0;
  };
  Rival rival(const Map& map, KeyFrame& current, const std::unordered_set<uint64_t>& skip, const Sim3& S_cw,
              double separation) AIE_REQUIRES(map_data);
  // The ratio test over places (LoopDetectorParams::max_rival_ratio), in the
  // candidate's map and, for a merge, in the current keyframe's own `map`.
  bool ambiguous(const Map& map, const Map& candidate_map, KeyFrame& current, const KeyFrame& candidate,
                 const LoopMatch& match) AIE_REQUIRES(map_data);
  // Caller holds the mutexes of the keyframes' maps (both, for a merge).
  std::optional<LoopMatch> match_candidate(const Map& map, const Map& candidate_map, KeyFrame& current,
                                           KeyFrame& candidate) AIE_REQUIRES(map_data);
  // The merge's motion check (LoopDetectorParams::max_speed_ratio, max_gap_speed_factor).
  bool continuous(const Map& active, const Map& other, const KeyFrame& current, const Sim3& S_cw) const
      AIE_REQUIRES(map_data);
  bool plausible(const Map& map, const KeyFrame& current, const KeyFrame& loop, const Sim3& S_cw) const
      AIE_REQUIRES(map_data);

  const KeyFrameDatabase& database_;
  LoopDetectorParams params_;
  StepTimes& times_;
  std::vector<Group> groups_;  // the candidate groups of the previous keyframe
  uint64_t groups_map_id_ = UINT64_MAX;
  bool has_loop_ = false;
  uint64_t last_loop_keyframe_id_ = 0;
  uint64_t attempts_ = 0;  // seeds the RANSAC of each candidate
  uint64_t rival_attempts_ = 0;  // and of each rival, apart, so that the accepted matches keep their seeds
  LoopDetection last_;
};

}  // namespace aie::slam
