#include "aie/slam/module/keyframe_policy.hpp"

#include <algorithm>
#include <cmath>

#include "aie/slam/log.hpp"
#include "aie/slam/module/local_mapping.hpp"

namespace aie::slam {

bool covered_view_needs_no_keyframe(const PointCoverage& coverage, int inliers, int reference_matches, double ratio) {
  constexpr double kMinTrackedShare = 0.5;
  return ratio > 0 && inliers >= kMinTrackedShare * reference_matches && coverage.exceeds(ratio);
}

KeyframePolicy::KeyframePolicy(const Config& config, double fps)
    : config_(config),
      max_frames_between_keyframes_(config.max_frames_between_keyframes > 0
                                        ? config.max_frames_between_keyframes
                                        : std::max(1, static_cast<int>(std::lround(fps > 0 ? fps : 30.0)))) {}

KeyframeDecision KeyframePolicy::decide(const KeyframeFigures& f,
                                        const std::function<PointCoverage(uint64_t)>& coverage) const {
  using Action = KeyframeDecision::Action;
  const uint64_t busy_frames = static_cast<uint64_t>(config_.busy_frames_after_keyframe);
  // Synchronously, and on recorded data (where tracking waits for local mapping
  // before each frame), keyframes are paced by frames: the same decisions on any
  // machine. Only a live camera's keyframes wait for an idle local mapping.
  const bool paced_by_frames = !config_.threaded || config_.wait_for_local_mapping;
  const bool idle = paced_by_frames ? f.frame_id > f.last_keyframe_frame_id + busy_frames : f.mapping_idle;
  const bool waited_max = f.frame_id >= f.last_keyframe_frame_id + max_frames_between_keyframes_;
  const bool few_tracked = f.inliers < config_.keyframe_tracked_ratio * f.reference_matches && f.inliers > 15;
  if (log::enabled(log::Level::trace))
    log::writef(log::Level::trace, "kfdec frame %llu inliers %d ref %d idle %d waited %d queued %zu",
                static_cast<unsigned long long>(f.frame_id), f.inliers, f.reference_matches, idle, waited_max,
                f.mapping_queued);
  KeyframeDecision decision;
  if (!few_tracked) return decision;
  // On a revisit a keyframe that culling would remove at once costs a whole
  // local mapping job and adds nothing. Only points that a keyframe older
  // than the local BA window also sees count: on a first pass (a dense run of
  // recent keyframes) the new keyframe also triangulates the ground coming
  // into view, and skipping it cost accuracy.
  const uint64_t window = static_cast<uint64_t>(config_.local_ba_window);
  if (config_.keyframe_covered_ratio > 0 && !waited_max && f.last_keyframe_id > window &&
      covered_view_needs_no_keyframe(coverage(f.last_keyframe_id - window), f.inliers, f.reference_matches,
                                     config_.keyframe_covered_ratio))
    return decision;
  const bool can_insert = f.frame_id > f.last_keyframe_frame_id && idle;
  if (paced_by_frames || idle) {
    if (waited_max || can_insert) decision.action = Action::Insert;
    return decision;
  }
  // A live camera (ORB-SLAM's monocular rule): once a keyframe is overdue, cut
  // the local BA short so that local mapping takes one of the next frames.
  if (!waited_max) return decision;
  decision.interrupt_local_ba = true;
  if (f.mapping_queued < static_cast<size_t>(config_.busy_keyframe_queue)) decision.action = Action::Insert;
  return decision;
}

}  // namespace aie::slam
