#include "aie/slam/module/pre_init_poser.hpp"

#include <algorithm>
#include <unordered_set>

#include "aie/slam/data/keyframe.hpp"
#include "aie/slam/feature/orb_matcher.hpp"
#include "aie/slam/log.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"

namespace aie::slam {

namespace {

// The pose a of the way along the motion from `from` to `to` (0: from, 1:
// to; outside [0, 1] extrapolated at the same rates).
Eigen::Isometry3d pose_along(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to, double a) {
  const Eigen::AngleAxisd delta(Eigen::Quaterniond(to.linear() * from.linear().transpose()).normalized());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(a * delta.angle(), delta.axis()).toRotationMatrix() * from.linear();
  T.translation() = (1 - a) * from.translation() + a * to.translation();
  return T;
}

}  // namespace

void PreInitPoser::add_matched(size_t record, const Frame& frame, const std::vector<int>& matches12) {
  if (config_.pose_frames_before_init) waiting_.push_back({record, frame, matches12});
}

void PreInitPoser::replace_reference(size_t old_reference_record, const Frame& old_reference, double new_reference_time) {
  if (!config_.pose_frames_before_init) {
    waiting_.clear();
    return;
  }
  for (WaitingFrame& w : waiting_) w.matches12.clear();
  waiting_.push_back({old_reference_record, old_reference, {}});
  std::sort(waiting_.begin(), waiting_.end(), [](const WaitingFrame& a, const WaitingFrame& b) { return a.record < b.record; });
  const double oldest = new_reference_time - kBackwardWindowS;
  waiting_.erase(std::remove_if(waiting_.begin(), waiting_.end(),
                                [&](const WaitingFrame& w) { return w.frame.timestamp < oldest; }),
                 waiting_.end());
}

std::vector<PreInitPoser::PosedFrame> PreInitPoser::pose(const Frame& reference, const KeyFrame& first,
                                                         const KeyFrame& second, double second_time) {
  std::vector<WaitingFrame> waiting = std::move(waiting_);
  waiting_.clear();
  std::vector<PosedFrame> posed;
  const double first_time = reference.timestamp;
  // After the first keyframe: its matches to the frame.
  for (WaitingFrame& w : waiting) {
    if (w.matches12.empty()) continue;
    Frame& f = w.frame;
    f.map_points.assign(f.size(), nullptr);
    f.outlier.assign(f.size(), false);
    int matched = 0;
    for (size_t i = 0; i < w.matches12.size() && i < first.map_points.size(); ++i) {
      const int j = w.matches12[i];
      const auto& mp = first.map_points[i];
      if (j < 0 || static_cast<size_t>(j) >= f.size() || !mp || mp->bad) continue;
      f.map_points[j] = mp;
      ++matched;
    }
    if (matched < config_.min_tracked_inliers) continue;
    // The motion over the initialiser's window (a second at most) is smooth:
    // the pose at the frame's time between the two keyframes is a close start.
    const double a = second_time > first_time ? (f.timestamp - first_time) / (second_time - first_time) : 0.5;
    f.T_cw = pose_along(first.T_cw, second.T_cw, a);
    if (optimize_pose(f) < config_.min_tracked_inliers) continue;
    posed.push_back({w.record, f.T_cw});
  }
  // Before it (earlier first frames were replaced): tracked backwards, frame
  // by frame, with the constant-velocity model and the projection search.
  Frame origin = reference;
  origin.T_cw = first.T_cw;
  origin.map_points = first.map_points;
  origin.outlier.assign(origin.size(), false);
  Frame next = origin;
  // The first step back repeats the two keyframes' mean motion.
  Eigen::Isometry3d next_next = second.T_cw;
  double next_next_time = second_time;
  // Every frame from the earliest kept to the reference is waiting (a frame
  // with too few features empties the list), so each step back is one frame.
  for (auto it = waiting.rbegin(); it != waiting.rend(); ++it) {
    if (!it->matches12.empty()) continue;
    Frame& f = it->frame;
    // The motion from next_next to next, repeated over this frame's time step.
    const double step = next_next_time > next.timestamp ? (next.timestamp - f.timestamp) / (next_next_time - next.timestamp) : 1.0;
    f.T_cw = pose_along(next.T_cw, next_next, -step);
    f.outlier.assign(f.size(), false);
    const int matches = match_last_frame(f, next);
    if (matches < kMinProjectionMatches || optimize_pose(f) < config_.min_tracked_inliers) break;
    // Each step keeps only what the last one matched; the first keyframe's
    // points not matched yet are searched again from the refined pose.
    discard_outliers(f);
    std::unordered_set<const MapPoint*> matched;
    for (const auto& mp : f.map_points)
      if (mp) matched.insert(mp.get());
    Frame rest = origin;
    for (auto& mp : rest.map_points)
      if (mp && matched.count(mp.get())) mp.reset();
    const int more = search_by_projection(f, rest, kProjectionRadiusPx);
    const int inliers = optimize_pose(f);
    if (log::enabled(log::Level::debug))
      log::writef(log::Level::debug, "backward frame %llu: %d + %d matches, %d inliers",
                  static_cast<unsigned long long>(f.id), matches, more, inliers);
    if (inliers < config_.min_tracked_inliers) break;
    posed.push_back({it->record, f.T_cw});
    discard_outliers(f);
    next_next = next.T_cw;
    next_next_time = next.timestamp;
    next = f;
  }
  return posed;
}

}  // namespace aie::slam
