#include "aie/slam/module/map_health.hpp"

#include <algorithm>
#include <cmath>

#include "aie/slam/data/camera_geometry.hpp"
#include "aie/slam/data/keyframe.hpp"
#include "aie/slam/log.hpp"

namespace aie::slam {

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// The distances from `from`'s camera of its points that `to`'s camera has in
// its image: the part of `from`'s view the two keyframes share.
std::vector<double> ranges_in_view_of(const KeyframeHealth& from, const KeyframeHealth& to) {
  std::vector<double> ranges;
  for (const Eigen::Vector3d& p : from.positions) {
    const Eigen::Vector3d pc = to.T_cw * p;
    if (pc.z() > 0 && to.camera->in_image(to.camera->project(pc))) ranges.push_back((p - from.center).norm());
  }
  return ranges;
}

}  // namespace

KeyframeHealth measure_keyframe(const KeyFrame& keyframe, int tracked) {
  KeyframeHealth h;
  h.timestamp = keyframe.timestamp;
  h.center = keyframe.camera_center();
  h.tracked = tracked;
  h.T_cw = keyframe.T_cw;
  h.camera = keyframe.camera;
  std::vector<double> ranges, depths;
  for (const auto& mp : keyframe.map_points) {
    if (!mp || mp->bad) continue;
    const double z = (keyframe.T_cw * mp->position).z();
    if (!(z > 0)) continue;
    depths.push_back(z);
    ranges.push_back((mp->position - h.center).norm());
    h.positions.push_back(mp->position);
  }
  h.points = static_cast<int>(ranges.size());
  h.median_range = median(ranges);
  h.median_depth = median(depths);
  return h;
}

double MapHealthMonitor::unexplained_shrink() const { return std::exp(log_shrink_); }

std::optional<CollapseVerdict> MapHealthMonitor::observe_keyframe(const KeyframeHealth& h) {
  if (h.points < params_.min_points || !(h.median_range > 0)) return std::nullopt;
  if (first_timestamp_ < 0) first_timestamp_ = h.timestamp;
  if (reference_range_ <= 0) {
    early_ranges_.push_back(h.median_range);
    if (h.timestamp - first_timestamp_ >= params_.reference_s) reference_range_ = median(early_ranges_);
  }
  double baseline = 0, before = 0, now = 0;
  size_t shared = 0;
  // A loop correction or a merge between the two keyframes moved the map
  // (its scale too): comparing across it would measure the correction, so
  // the comparison is skipped and this keyframe starts the next one.
  if (has_previous_ && previous_.map_corrections == h.map_corrections) {
    // Over the view both keyframes share (the previous one's points as they
    // were then, against this one's now): the fall in log distance beyond
    // what the baseline explains (baseline over distance bounds a static
    // point's relative change). A rise, or a fall the motion explains, pays
    // back what was accumulated; too small a shared view says nothing.
    baseline = (h.center - previous_.center).norm();
    const std::vector<double> then_ranges = ranges_in_view_of(previous_, h), now_ranges = ranges_in_view_of(h, previous_);
    shared = std::min(then_ranges.size(), now_ranges.size());
    before = median(then_ranges);
    now = median(now_ranges);
    const bool mostly_shared = then_ranges.size() >= params_.min_shared_share * previous_.positions.size() &&
                               now_ranges.size() >= params_.min_shared_share * h.positions.size();
    if (shared >= static_cast<size_t>(params_.min_points) && mostly_shared && before > 0 && now > 0)
      log_shrink_ = std::max(0.0, log_shrink_ + std::log(before / now) - baseline / before);
  }
  has_previous_ = true;
  previous_ = h;
  if (log::enabled(log::Level::debug))
    log::writef(log::Level::debug,
                "map health: map %llu t %.3f range %.4f depth %.4f baseline %.4f points %d tracked %d shared %zu "
                "(%.4f -> %.4f) shrink %.3f (reference %.4f)",
                static_cast<unsigned long long>(map_id_), h.timestamp, h.median_range, h.median_depth, baseline, h.points,
                h.tracked, shared, before, now, unexplained_shrink(), reference_range_);
  if (log_shrink_ <= std::log(params_.shrink_factor)) return std::nullopt;
  CollapseVerdict v;
  v.reason = "scale_shrink";
  const double reference = reference_range_ > 0 ? reference_range_ : median(early_ranges_);
  v.depth_ratio = reference > 0 ? h.median_range / reference : 0;
  v.unexplained = unexplained_shrink();
  return v;
}

}  // namespace aie::slam
