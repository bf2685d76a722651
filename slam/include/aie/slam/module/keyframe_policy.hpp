// The keyframe decision of tracking: from what a tracked frame's figures say
// (its inliers against the reference keyframe's, the frames since the last
// keyframe, how busy local mapping is) to insert, wait and insert, or not.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>

#include "aie/slam/config.hpp"

namespace aie::slam {

struct PointCoverage;

// The covered-view rule of the keyframe decision (Config::keyframe_covered_ratio):
// a view whose points are covered beyond `ratio` needs no keyframe, as long
// as it still tracks at least half of the reference keyframe's points (a
// frame losing its view keeps getting keyframes). `ratio` 0: never.
bool covered_view_needs_no_keyframe(const PointCoverage& coverage, int inliers, int reference_matches, double ratio);

// What tracking knows of a frame when it decides.
struct KeyframeFigures {
  uint64_t frame_id = 0;
  int inliers = 0;            // map points kept by the frame's pose optimisation against the local map
  int reference_matches = 0;  // the reference keyframe's points seen by reference_min_observations() keyframes
  uint64_t last_keyframe_frame_id = 0;  // the frame the last keyframe was made from
  uint64_t last_keyframe_id = 0;
  bool mapping_idle = false;  // threaded local mapping has nothing queued or running (read for a live camera only)
  size_t mapping_queued = 0;  // keyframes waiting in local mapping
};

struct KeyframeDecision {
  enum class Action { None, Insert };
  Action action = Action::None;
  // Cut the running local BA short (live camera, a keyframe overdue); may come with Action::None.
  bool interrupt_local_ba = false;
};

class KeyframePolicy {
 public:
  // fps sets the longest gap between keyframes when the config leaves it at 0.
  KeyframePolicy(const Config& config, double fps);

  int max_frames_between_keyframes() const { return max_frames_between_keyframes_; }
  // A young map's points are seen by two keyframes, later ones by three.
  static int reference_min_observations(size_t keyframes_in_map) { return keyframes_in_map <= 2 ? 2 : 3; }

  // `coverage(one_observer_before)` is the frame's point_coverage() counting
  // only points one of whose observers has an id below the bound; it is called
  // only when the covered-view rule can apply, as it walks every observation.
  KeyframeDecision decide(const KeyframeFigures& figures,
                          const std::function<PointCoverage(uint64_t one_observer_before)>& coverage) const;

 private:
  Config config_;
  int max_frames_between_keyframes_;
};

}  // namespace aie::slam
