#include "aie/slam/module/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <unordered_set>

#include "aie/slam/feature/orb_matcher.hpp"
#include "aie/slam/module/local_mapping.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"

namespace aie::slam {

const char* to_string(TrackingState state) {
  switch (state) {
    case TrackingState::NotInitialized: return "not_initialized";
    case TrackingState::Ok: return "ok";
    case TrackingState::Lost: return "lost";
  }
  return "unknown";
}

const char* to_string(InitFailure reason) {
  switch (reason) {
    case InitFailure::TooFewFeatures: return "too_few_features";
    case InitFailure::TooFewMatches: return "too_few_matches";
    case InitFailure::LowParallax: return "low_parallax";
    case InitFailure::Ambiguous: return "ambiguous";
    case InitFailure::TooFewTriangulated: return "too_few_triangulated";
    case InitFailure::BundleAdjustment: return "bundle_adjustment";
  }
  return "unknown";
}

Tracking::Tracking(const Config& config, Atlas& atlas, LocalMapping& local_mapping, double fps, StepTimes& times)
    : config_(config), times_(times), atlas_(atlas), local_mapping_(local_mapping), initializer_(config) {
  max_frames_between_keyframes_ = config.max_frames_between_keyframes > 0
                                      ? config.max_frames_between_keyframes
                                      : std::max(1, static_cast<int>(std::lround(fps > 0 ? fps : 30.0)));
  atlas_.create_map();
  stats_.maps = 1;
}

std::vector<Tracking::FrameRecord> Tracking::records() const {
  std::lock_guard<std::mutex> lock(records_mutex_);
  return records_;
}

Stats Tracking::stats() const {
  std::lock_guard<std::mutex> lock(records_mutex_);
  return stats_;
}

void Tracking::count_failure(InitFailure reason) {
  std::lock_guard<std::mutex> lock(records_mutex_);
  ++stats_.init_failures[to_string(reason)];
}

void Tracking::add_record(const Frame& frame, bool tracked, const Eigen::Isometry3d& T_c_ref) {
  FrameRecord r;
  r.timestamp = frame.timestamp;
  r.tracked = tracked && frame.reference_keyframe;
  if (r.tracked) {
    r.map = atlas_.active_map();
    r.reference = frame.reference_keyframe;
    r.T_c_ref = T_c_ref;
  }
  std::lock_guard<std::mutex> lock(records_mutex_);
  records_.push_back(r);
}

TrackResult Tracking::track(Frame frame) {
  if (first_timestamp_ < 0) first_timestamp_ = frame.timestamp;
  const double dt = last_timestamp_ >= 0 ? frame.timestamp - last_timestamp_ : 0.0;
  last_timestamp_ = frame.timestamp;
  frame.map_points.assign(frame.size(), nullptr);
  frame.outlier.assign(frame.size(), false);
  TrackResult result;
  result.features = static_cast<int>(frame.size());
  const TrackingState before = state_;

  if (state_ != TrackingState::Ok) {
    result = initialize(frame);
    result.features = static_cast<int>(frame.size());
  } else {
    std::shared_ptr<Map> map = atlas_.active_map();
    std::unique_lock<std::mutex> lock = [&] {
      ScopedStep step(times_, "track_wait_for_map_lock");
      return std::unique_lock<std::mutex>(map->mutex);
    }();
    // The last frame follows its reference keyframe, which local BA may have moved.
    if (last_frame_.reference_keyframe && !last_frame_.reference_keyframe->bad) {
      const Eigen::Isometry3d T_lr = last_frame_.T_cw * last_ref_pose_at_track_.inverse();
      last_frame_.T_cw = T_lr * last_frame_.reference_keyframe->T_cw;
    }
    bool ok = false;
    if (has_velocity_) {
      ScopedStep step(times_, "track_motion_model");
      ok = track_with_motion_model(frame);
    }
    if (!ok) {
      ScopedStep step(times_, "track_reference_keyframe");
      ok = track_reference_keyframe(frame);
    }
    int inliers = 0;
    if (ok) {
      ScopedStep step(times_, "track_local_map");
      ok = track_local_map(frame, inliers);
    }
    if (ok) {
      velocity_ = frame.T_cw * last_frame_.T_cw.inverse();
      has_velocity_ = true;
      result.state = TrackingState::Ok;
      result.has_pose = true;
      result.T_world_cam = frame.T_cw.inverse();
      result.inliers = inliers;
      const KeyframeDecision decision = decide_keyframe(frame, inliers);
      if (decision == KeyframeDecision::InsertAfterMapping) {
        ScopedStep step(times_, kWaitForMappingStep);
        lock.unlock();
        local_mapping_.wait_until_idle();
        lock.lock();
      }
      if (decision != KeyframeDecision::None) {
        create_keyframe(frame);
        result.new_keyframe = true;
      }
      // Outliers are not carried to the next frame.
      for (size_t i = 0; i < frame.size(); ++i)
        if (frame.outlier[i]) frame.map_points[i].reset();
      frame.reference_keyframe = reference_keyframe_;
      last_ref_pose_at_track_ = reference_keyframe_->T_cw;
      add_record(frame, true, frame.T_cw * last_ref_pose_at_track_.inverse());
      last_frame_ = frame;
      last_frame_tracked_ = true;
      lock.unlock();
    } else {
      lock.unlock();
      result.state = TrackingState::Lost;
      add_record(frame, false);
      start_new_map();
    }
  }
  {
    std::lock_guard<std::mutex> lock(records_mutex_);
    ++stats_.frames;
    if (result.state == TrackingState::Ok) {
      ++stats_.frames_tracked;
      if (before == TrackingState::Ok) stats_.tracking_duration_s += dt;
    } else if (result.state == TrackingState::Lost) {
      ++stats_.frames_lost;
    } else {
      ++stats_.frames_not_initialized;
    }
    stats_.maps = static_cast<int>(atlas_.maps().size());
  }
  return result;
}

void Tracking::start_new_map() {
  // Part 2 will try relocalisation first; for now a fresh map is started.
  atlas_.create_map();
  state_ = TrackingState::NotInitialized;
  initializer_.reset();
  waiting_.clear();
  has_velocity_ = false;
  last_frame_tracked_ = false;
  reference_keyframe_.reset();
  local_keyframes_.clear();
  local_points_.clear();
  last_frame_ = Frame();
}

TrackResult Tracking::initialize(Frame& frame) {
  TrackResult result;
  result.state = TrackingState::NotInitialized;
  if (static_cast<int>(frame.size()) < config_.init_min_features) {
    count_failure(InitFailure::TooFewFeatures);
    initializer_.reset();
    waiting_.clear();
    add_record(frame, false);
    return result;
  }
  const bool window_expired =
      initializer_.has_reference() && frame.timestamp - initializer_.reference().timestamp > config_.init_max_window_s;
  if (!initializer_.has_reference() || window_expired) {
    replace_reference(frame);
    return result;
  }
  const uint64_t seed = config_.seed + 7919 * init_attempts_++;
  MonocularInitializer::Attempt attempt = initializer_.try_initialize(frame, seed);
  if (attempt.all_levels) {
    std::lock_guard<std::mutex> lock(records_mutex_);
    ++stats_.init_all_level_attempts;
  }
  if (std::getenv("AIE_SLAM_DEBUG"))
    std::fprintf(stderr, "init frame %llu: %d matches%s, ok %d reason %s%s H %d parallax %.2f SH %.0f SF %.0f third view %d / %d (%.2f / %.2f)\n",
                 (unsigned long long)frame.id, attempt.matches, attempt.all_levels ? " (all levels)" : "", attempt.ok, to_string(attempt.failure),
                 attempt.geometry.other_model_refused ? " (the other model sided with a rival)" : "",
                 attempt.geometry.used_homography, attempt.geometry.parallax_deg, attempt.geometry.score_h,
                 attempt.geometry.score_f, attempt.third_view.support[0], attempt.third_view.support[1], attempt.third_view.share[0],
                 attempt.third_view.share[1]);
  if (!attempt.ok) {
    count_failure(attempt.failure);
    if (attempt.failure == InitFailure::TooFewMatches) {
      // The reference has drifted out of view: start again from this frame.
      replace_reference(frame);
    } else {
      if (config_.pose_frames_before_init) {
        std::lock_guard<std::mutex> lock(records_mutex_);
        waiting_.push_back({records_.size(), frame, attempt.matches12});
      }
      add_record(frame, false);
    }
    return result;
  }
  if (!create_initial_map(frame, attempt)) {
    count_failure(InitFailure::BundleAdjustment);
    initializer_.reset();
    waiting_.clear();
    add_record(frame, false);
    return result;
  }
  state_ = TrackingState::Ok;
  result.state = TrackingState::Ok;
  result.has_pose = true;
  result.T_world_cam = frame.T_cw.inverse();
  result.inliers = frame.matched_inliers();
  result.new_keyframe = true;
  result.initialized_now = true;
  {
    std::lock_guard<std::mutex> lock(records_mutex_);
    if (stats_.init_time_s < 0) {
      stats_.init_time_s = frame.timestamp - first_timestamp_;
      stats_.init_min_parallax_deg = attempt.min_parallax_deg;
    }
    // The reference frame is now the map's first keyframe.
    FrameRecord& r = records_[reference_record_index_];
    r.tracked = true;
    r.map = atlas_.active_map();
    r.reference = local_keyframes_.front();
    r.T_c_ref = Eigen::Isometry3d::Identity();
    ++stats_.frames_tracked;
    --stats_.frames_not_initialized;
  }
  add_record(frame, true, Eigen::Isometry3d::Identity());  // the frame is the second keyframe
  return result;
}

bool Tracking::create_initial_map(Frame& frame, const MonocularInitializer::Attempt& attempt) {
  std::shared_ptr<Map> map = atlas_.active_map();
  std::unique_lock<std::mutex> lock(map->mutex);
  map->clear();
  map->coarse_start = attempt.all_levels;
  Frame& ref = initializer_.reference();
  ref.T_cw = Eigen::Isometry3d::Identity();
  ref.map_points.assign(ref.size(), nullptr);
  ref.outlier.assign(ref.size(), false);
  frame.T_cw = Eigen::Isometry3d::Identity();
  frame.T_cw.linear() = attempt.geometry.R21;
  frame.T_cw.translation() = attempt.geometry.t21;
  auto kf1 = std::make_shared<KeyFrame>(atlas_.next_keyframe_id(), map->id, ref);
  auto kf2 = std::make_shared<KeyFrame>(atlas_.next_keyframe_id(), map->id, frame);
  map->add_keyframe(kf1);
  map->add_keyframe(kf2);
  for (size_t i1 = 0; i1 < attempt.matches12.size(); ++i1) {
    const int i2 = attempt.matches12[i1];
    if (i2 < 0 || !attempt.geometry.triangulated[i1]) continue;
    auto mp = std::make_shared<MapPoint>(atlas_.next_point_id(), map->id, attempt.geometry.points[i1], kf2.get());
    kf1->map_points[i1] = mp;
    kf2->map_points[i2] = mp;
    mp->add_observation(kf1.get(), static_cast<int>(i1));
    mp->add_observation(kf2.get(), i2);
    mp->compute_distinctive_descriptor();
    mp->update_normal_and_depth();
    map->add_point(mp);
  }
  kf1->update_connections();
  kf2->update_connections();
  BundleAdjuster ba;
  ba.collect_global(*map);
  ba.solve(20, 0);
  ba.apply(*map);
  const double median = kf1->median_depth();
  if (!(median > 0) || kf2->tracked_points(1) < 50) {
    map->clear();
    return false;
  }
  // Scale so that the first keyframe's median depth is 1.
  const double s = 1.0 / median;
  kf2->T_cw.translation() *= s;
  for (const auto& [pid, mp] : map->points()) {
    mp->position *= s;
    mp->update_normal_and_depth();
  }
  frame.T_cw = kf2->T_cw;
  for (size_t i = 0; i < frame.size(); ++i) {
    frame.map_points[i] = kf2->map_points[i];
    frame.outlier[i] = false;
  }
  frame.reference_keyframe = kf2;
  reference_keyframe_ = kf2;
  last_ref_pose_at_track_ = kf2->T_cw;
  last_keyframe_frame_id_ = frame.id;
  last_keyframe_id_ = kf2->id;
  local_keyframes_ = {kf1, kf2};
  local_points_.clear();
  for (const auto& [pid, mp] : map->points()) local_points_.push_back(mp);
  last_frame_ = frame;
  last_frame_tracked_ = true;
  has_velocity_ = false;
  pose_waiting_frames(ref, kf1, kf2, frame.timestamp);
  lock.unlock();
  local_mapping_.insert(map, {kf1, kf2});
  return true;
}

namespace {

constexpr int kMinProjectionMatches = 20;
constexpr double kProjectionRadiusPx = 15.0;

// The last frame's points projected with frame.T_cw and matched within 15 px
// of where they land, or 30 px when that finds under kMinProjectionMatches
// (ORB-SLAM's motion-model search). Returns the matches.
int match_last_frame(Frame& frame, const Frame& last) {
  std::fill(frame.map_points.begin(), frame.map_points.end(), nullptr);
  int matches = search_by_projection(frame, last, kProjectionRadiusPx);
  if (matches < kMinProjectionMatches) {
    std::fill(frame.map_points.begin(), frame.map_points.end(), nullptr);
    matches = search_by_projection(frame, last, 2 * kProjectionRadiusPx);
  }
  return matches;
}

// Frames tracked backwards from the map's first keyframe reach this far back
// in time at most: the frames kept for it cost memory (~0.3 MB each before
// initialisation), and the view there has moved on.
constexpr double kBackwardWindowS = 2.0;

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

void Tracking::replace_reference(const Frame& frame) {
  if (config_.pose_frames_before_init && initializer_.has_reference()) {
    for (WaitingFrame& w : waiting_) w.matches12.clear();
    waiting_.push_back({reference_record_index_, initializer_.reference(), {}});
    std::sort(waiting_.begin(), waiting_.end(), [](const WaitingFrame& a, const WaitingFrame& b) { return a.record < b.record; });
    const double oldest = frame.timestamp - kBackwardWindowS;
    waiting_.erase(std::remove_if(waiting_.begin(), waiting_.end(),
                                  [&](const WaitingFrame& w) { return w.frame.timestamp < oldest; }),
                   waiting_.end());
  } else {
    waiting_.clear();
  }
  initializer_.set_reference(frame);
  add_record(frame, false);
  reference_record_index_ = records_.size() - 1;
}

void Tracking::pose_waiting_frames(const Frame& reference, const std::shared_ptr<KeyFrame>& first_keyframe,
                                   const std::shared_ptr<KeyFrame>& second_keyframe, double second_time) {
  const KeyFrame& first = *first_keyframe;
  const KeyFrame& second = *second_keyframe;
  std::vector<WaitingFrame> waiting = std::move(waiting_);
  waiting_.clear();
  const double first_time = reference.timestamp;
  auto mark_posed = [&](const WaitingFrame& w) {
    std::lock_guard<std::mutex> lock(records_mutex_);
    FrameRecord& r = records_[w.record];
    r.tracked = true;
    r.map = atlas_.active_map();
    r.reference = first_keyframe;
    r.T_c_ref = w.frame.T_cw * first.T_cw.inverse();
    ++stats_.frames_tracked;
    --stats_.frames_not_initialized;
    ++stats_.frames_posed_after_init;
  };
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
    mark_posed(w);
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
  // Every frame from the earliest kept to the reference is in `waiting` (a
  // frame with too few features empties it), so each step back is one frame.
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
    if (std::getenv("AIE_SLAM_DEBUG"))
      std::fprintf(stderr, "backward frame %llu: %d + %d matches, %d inliers\n", (unsigned long long)f.id, matches, more, inliers);
    if (inliers < config_.min_tracked_inliers) break;
    mark_posed(*it);
    discard_outliers(f);
    next_next = next.T_cw;
    next_next_time = next.timestamp;
    next = f;
  }
}

void Tracking::discard_outliers(Frame& frame) {
  for (size_t i = 0; i < frame.size(); ++i) {
    if (frame.outlier[i]) {
      frame.map_points[i].reset();
      frame.outlier[i] = false;
    }
  }
}

bool Tracking::track_with_motion_model(Frame& frame) {
  frame.T_cw = velocity_ * last_frame_.T_cw;
  if (match_last_frame(frame, last_frame_) < kMinProjectionMatches) return false;
  optimize_pose(frame);
  discard_outliers(frame);
  return frame.matched_inliers() >= 10;
}

bool Tracking::track_reference_keyframe(Frame& frame) {
  if (!reference_keyframe_ || reference_keyframe_->bad) return false;
  std::fill(frame.map_points.begin(), frame.map_points.end(), nullptr);
  const int matches = search_by_descriptor(*reference_keyframe_, frame);
  if (matches < 15) return false;
  frame.T_cw = last_frame_.T_cw;
  optimize_pose(frame);
  discard_outliers(frame);
  return frame.matched_inliers() >= 10;
}

void Tracking::update_local_map(Frame& frame) {
  // Keyframes that see the frame's points, weighted by how many.
  std::map<uint64_t, std::pair<KeyFrame*, int>> counts;
  for (size_t i = 0; i < frame.size(); ++i) {
    const auto& mp = frame.map_points[i];
    if (!mp) continue;
    if (mp->bad) {
      frame.map_points[i].reset();
      continue;
    }
    for (const auto& [kid, obs] : mp->observations) {
      auto& c = counts[kid];
      c.first = obs.first;
      ++c.second;
    }
  }
  local_keyframes_.clear();
  KeyFrame* best = nullptr;
  int best_count = 0;
  for (const auto& [kid, c] : counts) {
    if (c.first->bad) continue;
    if (c.second > best_count) {
      best_count = c.second;
      best = c.first;
    }
    c.first->marked_for_tracking = frame.id;
    local_keyframes_.push_back(c.first->shared_from_this());
  }
  // Plus their best neighbours, children and parent, up to 80 keyframes.
  constexpr size_t kMaxLocalKeyframes = 80;
  const size_t direct = local_keyframes_.size();
  for (size_t k = 0; k < direct && local_keyframes_.size() < kMaxLocalKeyframes; ++k) {
    KeyFrame* kf = local_keyframes_[k].get();
    auto add = [&](KeyFrame* n) {
      if (!n || n->bad || n->marked_for_tracking == frame.id) return;
      n->marked_for_tracking = frame.id;
      local_keyframes_.push_back(n->shared_from_this());
    };
    for (KeyFrame* n : kf->best_covisibles(10)) add(n);
    for (const auto& [cid, child] : kf->children) add(child);
    add(kf->parent.get());
  }
  if (best) reference_keyframe_ = best->shared_from_this();
  add_revisited_keyframes(frame);
  local_points_.clear();
  for (const auto& kf : local_keyframes_)
    for (const auto& mp : kf->map_points) {
      if (!mp || mp->bad || mp->marked_local_points == frame.id) continue;
      mp->marked_local_points = frame.id;
      local_points_.push_back(mp);
    }
}

void Tracking::add_revisited_keyframes(const Frame& frame) {
  // The covisibility graph does not lead back to a place mapped a lap ago:
  // find its keyframes by pose instead (Config::revisit_keyframes).
  if (config_.revisit_keyframes <= 0 || !reference_keyframe_) return;
  const double depth = reference_keyframe_->median_depth();
  if (!(depth > 0)) return;
  const double max_distance = config_.revisit_distance * depth;
  const double min_cos = std::cos(config_.revisit_max_angle_deg * M_PI / 180.0);
  const Eigen::Vector3d center = frame.camera_center();
  const Eigen::Vector3d axis = frame.T_cw.rotation().row(2).transpose();
  std::vector<std::pair<double, KeyFrame*>> near;
  for (const auto& [kid, kf] : atlas_.active_map()->keyframes()) {
    if (kf->bad || kf->marked_for_tracking == frame.id) continue;
    const double d = (kf->camera_center() - center).norm();
    if (d > max_distance) continue;
    if (kf->T_cw.rotation().row(2).dot(axis.transpose()) < min_cos) continue;
    near.emplace_back(d, kf.get());
  }
  const size_t n = std::min(near.size(), static_cast<size_t>(config_.revisit_keyframes));
  std::partial_sort(near.begin(), near.begin() + n, near.end(),
                    [](const auto& a, const auto& b) { return a.first < b.first || (a.first == b.first && a.second->id < b.second->id); });
  for (size_t i = 0; i < n; ++i) {
    near[i].second->marked_for_tracking = frame.id;
    local_keyframes_.push_back(near[i].second->shared_from_this());
  }
}

bool Tracking::track_local_map(Frame& frame, int& inliers) {
  {
    ScopedStep step(times_, "update_local_map");
    update_local_map(frame);
  }
  for (const auto& mp : frame.map_points) {
    if (!mp) continue;
    ++mp->visible;
    mp->marked_for_tracking = frame.id;  // already matched: the projection search skips it
  }
  {
    ScopedStep step(times_, "search_local_points");
    search_by_projection(frame, local_points_, 1.0);
  }
  {
    ScopedStep step(times_, "optimize_pose");
    optimize_pose(frame);
  }
  inliers = 0;
  for (size_t i = 0; i < frame.size(); ++i) {
    const auto& mp = frame.map_points[i];
    if (!mp) continue;
    if (frame.outlier[i]) continue;
    ++mp->found;
    if (!mp->observations.empty()) ++inliers;
  }
  return inliers >= config_.min_tracked_inliers;
}

bool covered_view_needs_no_keyframe(const PointCoverage& coverage, int inliers, int reference_matches, double ratio) {
  constexpr double kMinTrackedShare = 0.5;
  return ratio > 0 && inliers >= kMinTrackedShare * reference_matches && coverage.exceeds(ratio);
}

Tracking::KeyframeDecision Tracking::decide_keyframe(const Frame& frame, int inliers) const {
  const std::shared_ptr<Map> map = atlas_.active_map();
  const int min_observations = map->keyframes().size() <= 2 ? 2 : 3;
  const int reference_matches = reference_keyframe_ ? reference_keyframe_->tracked_points(min_observations) : 0;
  const bool idle = config_.threaded ? local_mapping_.idle()
                                     : frame.id > last_keyframe_frame_id_ + static_cast<uint64_t>(config_.busy_frames_after_keyframe);
  const bool waited_max = frame.id >= last_keyframe_frame_id_ + max_frames_between_keyframes_;
  const bool few_tracked = inliers < config_.keyframe_tracked_ratio * reference_matches && inliers > 15;
  if (std::getenv("AIE_SLAM_DEBUG"))
    std::fprintf(stderr, "kfdec frame %llu inliers %d ref %d idle %d waited %d queued %zu\n", (unsigned long long)frame.id,
                 inliers, reference_matches, idle, waited_max, local_mapping_.queued());
  if (!few_tracked) return KeyframeDecision::None;
  // On a revisit a keyframe that culling would remove at once costs a whole
  // local mapping job and adds nothing. Only points that a keyframe older
  // than the local BA window also sees count: on a first pass (a dense run of
  // recent keyframes) the new keyframe also triangulates the ground coming
  // into view, and skipping it cost accuracy.
  const uint64_t window = static_cast<uint64_t>(config_.local_ba_window);
  if (config_.keyframe_covered_ratio > 0 && !waited_max && last_keyframe_id_ > window &&
      covered_view_needs_no_keyframe(point_coverage(*frame.features, frame.map_points, &frame.outlier, nullptr,
                                                    kCoveringKeyframes, last_keyframe_id_ - window),
                                     inliers, reference_matches, config_.keyframe_covered_ratio))
    return KeyframeDecision::None;
  // The synchronous local mapping's "busy" is a frame count: nothing to wait for.
  const bool can_insert = frame.id > last_keyframe_frame_id_ && idle;
  if (!config_.threaded || idle) return waited_max || can_insert ? KeyframeDecision::Insert : KeyframeDecision::None;
  // Local mapping is busy. Recorded data: soon wait for it, without cutting its
  // BA short (BAs cut short, one after another, let the scale drift).
  if (config_.wait_for_local_mapping)
    return frame.id > last_keyframe_frame_id_ + static_cast<uint64_t>(config_.busy_frames_after_keyframe)
               ? KeyframeDecision::InsertAfterMapping
               : KeyframeDecision::None;
  // A live camera (ORB-SLAM's monocular rule): once a keyframe is overdue, cut
  // the local BA short so that local mapping takes one of the next frames.
  if (!waited_max) return KeyframeDecision::None;
  local_mapping_.interrupt_ba();
  return local_mapping_.queued() < static_cast<size_t>(config_.busy_keyframe_queue) ? KeyframeDecision::Insert
                                                                                    : KeyframeDecision::None;
}

void Tracking::create_keyframe(Frame& frame) {
  std::shared_ptr<Map> map = atlas_.active_map();
  for (size_t i = 0; i < frame.size(); ++i)
    if (frame.outlier[i]) frame.map_points[i].reset();
  auto kf = std::make_shared<KeyFrame>(atlas_.next_keyframe_id(), map->id, frame);
  map->add_keyframe(kf);
  for (size_t i = 0; i < kf->map_points.size(); ++i) {
    const auto& mp = kf->map_points[i];
    if (!mp || mp->bad) {
      kf->map_points[i].reset();
      continue;
    }
    mp->add_observation(kf.get(), static_cast<int>(i));
    mp->update_normal_and_depth();
    mp->compute_distinctive_descriptor();
  }
  kf->update_connections();
  reference_keyframe_ = kf;
  last_keyframe_frame_id_ = frame.id;
  last_keyframe_id_ = kf->id;
  local_mapping_.insert(map, {kf});
}

}  // namespace aie::slam
