#include "aie/slam/module/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "aie/slam/feature/orb_matcher.hpp"
#include "aie/slam/log.hpp"
#include "aie/slam/module/local_mapping.hpp"
#include "aie/slam/module/map_merge.hpp"
#include "aie/slam/module/relocalizer.hpp"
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

Tracking::Tracking(const Config& config, Atlas& atlas, LocalMapping& local_mapping, double fps, StepTimes& times,
                   const Relocalizer* relocalizer)
    : config_(config),
      times_(times),
      atlas_(atlas),
      local_mapping_(local_mapping),
      keyframe_policy_(config, fps),
      poser_(config),
      initializer_(config),
      relocalizer_(config.relocalisation_window_s > 0 ? relocalizer : nullptr) {
  atlas_.create_map();
}

size_t Tracking::add_record(const Frame& frame, bool tracked, const Eigen::Isometry3d& T_c_ref) {
  if (tracked && frame.reference_keyframe)
    return recorder_.add_tracked(frame.timestamp, atlas_.active_map(), frame.reference_keyframe, T_c_ref);
  return recorder_.add_untracked(frame.timestamp);
}

TrackResult Tracking::track(Frame frame) {
  frame.map_points.assign(frame.size(), nullptr);
  frame.outlier.assign(frame.size(), false);
  TrackResult result;
  result.features = static_cast<int>(frame.size());
  const TrackingState before = state_;
  if (loaded_start_pending_) {
    loaded_start_pending_ = false;
    lost_frame_id_ = frame.id;
    lost_timestamp_ = last_timestamp_ = frame.timestamp;
  }

  if (state_ != TrackingState::Ok) {
    // While lost, and until a new map has started, relocalisation comes first.
    const bool relocalized = relocalizer_ && lost_once_ && relocalize(frame, result);
    if (relocalized) {
    } else if (state_ == TrackingState::Lost) {
      result.state = TrackingState::Lost;
      add_record(frame, false);
      // Only frames that could be tried use up the window: a blackout does not.
      if (static_cast<int>(frame.size()) >= Relocalizer::kMinFeatures) lost_tried_s_ += frame.timestamp - last_timestamp_;
      if (lost_tried_s_ >= config_.relocalisation_window_s && !config_.localisation_only) start_new_map();
    } else {
      result = initialize(frame);
    }
    result.features = static_cast<int>(frame.size());
  } else {
    std::shared_ptr<Map> map = atlas_.active_map();
    if (config_.threaded && config_.wait_for_local_mapping && !local_mapping_.idle()) {
      // Recorded data: no frame is tracked on a map whose last keyframe local
      // mapping has not finished (docs/design/0006), so a frame meets the map
      // the synchronous mode would give it and the result does not depend on
      // the machine's speed; decoding, enhancing and extracting still overlap.
      ScopedStep step(times_, kWaitForMappingStep);
      local_mapping_.wait_until_idle();
    }
    std::optional<ScopedStep> waiting_for_lock(std::in_place, times_, "track_wait_for_map_lock");
    MapLock lock(map->mutex);
    waiting_for_lock.reset();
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
      // No keyframe for a while after a relocalisation into a grown map (ORB-SLAM's rule).
      KeyframeDecision decision;
      if (!config_.localisation_only && !(recently_relocalized(frame) && atlas_.active_map()->keyframes().size() >
                                               static_cast<size_t>(keyframe_policy_.max_frames_between_keyframes())))
        decision = decide_keyframe(frame, inliers);
      if (decision.interrupt_local_ba) local_mapping_.interrupt_ba();
      if (decision.action != KeyframeDecision::Action::None) {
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
      lock.unlock();
      if (collapse_) {
        result.map_collapsed = true;
        leave_collapsed_map(frame, *collapse_);
      }
    } else {
      lock.unlock();
      result.state = TrackingState::Lost;
      add_record(frame, false);
      lost(frame);
    }
  }
  if (result.has_pose) result.map_id = static_cast<int64_t>(atlas_.active_map()->id);
  last_timestamp_ = frame.timestamp;
  recorder_.count_frame(frame.timestamp, before, result.state, static_cast<int>(atlas_.map_count()));
  return result;
}

void Tracking::lost(const Frame& frame) {
  lost_once_ = true;
  lost_frame_id_ = frame.id;
  lost_timestamp_ = frame.timestamp;
  lost_tried_s_ = 0;
  lost_map_id_ = atlas_.active_map()->id;
  has_velocity_ = false;
  if (!relocalizer_) {
    start_new_map();
    return;
  }
  state_ = TrackingState::Lost;
}

void Tracking::start_lost_in_loaded_atlas() {
  state_ = TrackingState::Lost;
  lost_once_ = true;
  lost_tried_s_ = 0;
  lost_map_id_ = atlas_.active_map()->id;
  has_velocity_ = false;
  loaded_start_pending_ = true;
}

bool Tracking::relocalize(Frame& frame, TrackResult& result) {
  ScopedStep step(times_, "relocalisation");
  const std::vector<KeyFrameDatabase::Candidate> candidates = relocalizer_->candidates(frame);
  if (frame.words) recorder_.count_relocalisation_attempt();
  for (const KeyFrameDatabase::Candidate& candidate : candidates) {
    if (collapsed_maps_.count(candidate.map->id)) continue;  // its recent keyframes are wrong
    MapLock lock(candidate.map->mutex);
    // Merged into another map since the query (loop thread): it is empty now.
    if (!candidate.map->keyframe(candidate.keyframe->id)) continue;
    const Relocalizer::Attempt attempt = relocalizer_->try_candidate(frame, candidate);
    if (log::enabled(log::Level::debug))
      log::writef(log::Level::debug, "relocalisation frame %llu, keyframe %llu of map %llu (score %.3f): %d BoW matches, %d PnP inliers, %d after the search%s",
                  static_cast<unsigned long long>(frame.id), static_cast<unsigned long long>(candidate.keyframe->id),
                  static_cast<unsigned long long>(candidate.map->id), candidate.accumulated, attempt.bow_matches,
                  attempt.pnp_inliers, attempt.inliers, attempt.accepted ? ", accepted" : "");
    if (!attempt.accepted) continue;
    // The local map has the last word: it needs relocalisation_min_inliers too.
    const std::shared_ptr<Map> previous = atlas_.active_map();
    atlas_.set_active(candidate.map);
    reference_keyframe_ = candidate.keyframe;
    const bool was_relocalized = relocalized_once_;
    const uint64_t was_frame = last_relocalized_frame_id_;
    relocalized_once_ = true;
    last_relocalized_frame_id_ = frame.id;
    int inliers = 0;
    if (!track_local_map(frame, inliers) || !reference_keyframe_ || reference_keyframe_->bad) {
      atlas_.set_active(previous);
      relocalized_once_ = was_relocalized;
      last_relocalized_frame_id_ = was_frame;
      reference_keyframe_.reset();
      std::fill(frame.map_points.begin(), frame.map_points.end(), nullptr);
      std::fill(frame.outlier.begin(), frame.outlier.end(), false);
      continue;
    }
    for (size_t i = 0; i < frame.size(); ++i)
      if (frame.outlier[i]) frame.map_points[i].reset();
    const TrackingState before = state_;
    state_ = TrackingState::Ok;
    new_map_pending_ = false;
    initializer_.reset();
    poser_.clear();
    has_velocity_ = false;
    frame.reference_keyframe = reference_keyframe_;
    last_ref_pose_at_track_ = reference_keyframe_->T_cw;
    add_record(frame, true, frame.T_cw * last_ref_pose_at_track_.inverse());
    last_frame_ = frame;
    Relocalisation r;
    r.timestamp = frame.timestamp;
    r.frames_lost = static_cast<int>(frame.id - lost_frame_id_);
    r.seconds_lost = frame.timestamp - lost_timestamp_;
    r.map_id = candidate.map->id;
    r.other_map = candidate.map->id != lost_map_id_;
    recorder_.count_relocalisation(r);
    log::writef(log::Level::info, "relocalised frame %llu in map %llu after %d frames lost (%s state)",
                static_cast<unsigned long long>(frame.id), static_cast<unsigned long long>(candidate.map->id),
                r.frames_lost, to_string(before));
    result = TrackResult();
    result.state = TrackingState::Ok;
    result.has_pose = true;
    result.T_world_cam = frame.T_cw.inverse();
    result.inliers = inliers;
    result.relocalized = true;
    return true;
  }
  return false;
}

void Tracking::start_new_map() {
  // The map itself is created when the initialiser succeeds, so that a
  // relocalisation before then leaves no empty map behind.
  new_map_pending_ = true;
  state_ = TrackingState::NotInitialized;
  initializer_.reset();
  poser_.clear();
  has_velocity_ = false;
  reference_keyframe_.reset();
  local_keyframes_.clear();
  local_points_.clear();
  last_frame_ = Frame();
}

TrackResult Tracking::initialize(Frame& frame) {
  TrackResult result;
  result.state = TrackingState::NotInitialized;
  if (static_cast<int>(frame.size()) < config_.init_min_features) {
    recorder_.count_init_failure(InitFailure::TooFewFeatures);
    initializer_.reset();
    poser_.clear();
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
  if (attempt.all_levels) recorder_.count_all_level_attempt();
  if (log::enabled(log::Level::debug))
    log::writef(log::Level::debug,
                "init frame %llu: %d matches%s, ok %d reason %s%s H %d parallax %.2f SH %.0f SF %.0f third view %d / %d (%.2f / %.2f)",
                static_cast<unsigned long long>(frame.id), attempt.matches, attempt.all_levels ? " (all levels)" : "",
                attempt.ok, to_string(attempt.failure),
                attempt.geometry.other_model_refused ? " (the other model sided with a rival)" : "",
                attempt.geometry.used_homography, attempt.geometry.parallax_deg, attempt.geometry.score_h,
                attempt.geometry.score_f, attempt.third_view.support[0], attempt.third_view.support[1],
                attempt.third_view.share[0], attempt.third_view.share[1]);
  if (!attempt.ok) {
    recorder_.count_init_failure(attempt.failure);
    if (attempt.failure == InitFailure::TooFewMatches) {
      // The reference has drifted out of view: start again from this frame.
      replace_reference(frame);
    } else {
      poser_.add_matched(add_record(frame, false), frame, attempt.matches12);
    }
    return result;
  }
  if (!create_initial_map(frame, attempt)) {
    recorder_.count_init_failure(InitFailure::BundleAdjustment);
    initializer_.reset();
    poser_.clear();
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
  recorder_.count_initialisation(frame.timestamp, attempt.min_parallax_deg);
  // The reference frame is now the map's first keyframe.
  recorder_.set_tracked(reference_record_index_, atlas_.active_map(), local_keyframes_.front(),
                        Eigen::Isometry3d::Identity(), false);
  add_record(frame, true, Eigen::Isometry3d::Identity());  // the frame is the second keyframe
  return result;
}

bool Tracking::create_initial_map(Frame& frame, const MonocularInitializer::Attempt& attempt) {
  if (new_map_pending_) {
    atlas_.create_map();
    new_map_pending_ = false;
  }
  std::shared_ptr<Map> map = atlas_.active_map();
  MapLock lock(map->mutex);
  map->clear();
  map->coarse_start = attempt.all_levels;
  health_.erase(map->id);  // a failed start's keyframes are gone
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
  has_velocity_ = false;
  for (const PreInitPoser::PosedFrame& posed : poser_.pose(ref, *kf1, *kf2, frame.timestamp))
    recorder_.set_tracked(posed.record, map, kf1, posed.T_cw * kf1->T_cw.inverse(), true);
  lock.unlock();
  local_mapping_.insert(map, {kf1, kf2});
  return true;
}

void Tracking::replace_reference(const Frame& frame) {
  if (initializer_.has_reference())
    poser_.replace_reference(reference_record_index_, initializer_.reference(), frame.timestamp);
  else
    poser_.clear();
  initializer_.set_reference(frame);
  reference_record_index_ = add_record(frame, false);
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
    auto add = [&](KeyFrame* n) AIE_REQUIRES(map_data) {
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
  // Right after a relocalisation the local map must confirm it with more (ORB-SLAM's rule).
  const int needed = recently_relocalized(frame) ? std::max(config_.min_tracked_inliers, config_.relocalisation_min_inliers)
                                                 : config_.min_tracked_inliers;
  return inliers >= needed;
}

KeyframeDecision Tracking::decide_keyframe(const Frame& frame, int inliers) const {
  KeyframeFigures figures;
  figures.frame_id = frame.id;
  figures.inliers = inliers;
  const int min_observations = KeyframePolicy::reference_min_observations(atlas_.active_map()->keyframes().size());
  figures.reference_matches = reference_keyframe_ ? reference_keyframe_->tracked_points(min_observations) : 0;
  figures.last_keyframe_frame_id = last_keyframe_frame_id_;
  figures.last_keyframe_id = last_keyframe_id_;
  if (config_.threaded) figures.mapping_idle = local_mapping_.idle();
  figures.mapping_queued = local_mapping_.queued();
  // The policy calls `coverage` from within this call, under the lock held here.
  // Old keyframes that view a revisit's own new points without a twin count
  // as observers: those points would otherwise make every next frame look new.
  return keyframe_policy_.decide(figures, [&frame](uint64_t one_observer_before) AIE_REQUIRES(map_data) {
    return point_coverage(*frame.features, frame.map_points, &frame.outlier, nullptr, kCoveringKeyframes,
                          one_observer_before, true);
  });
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
  if (config_.detect_map_collapse) collapse_ = watch_map_health(*map, *kf, frame.matched_inliers());
  reference_keyframe_ = kf;
  last_keyframe_frame_id_ = frame.id;
  last_keyframe_id_ = kf->id;
  local_mapping_.insert(map, {kf});
}

std::optional<CollapseVerdict> Tracking::watch_map_health(const Map& map, const KeyFrame& keyframe, int tracked) {
  MapHealthMonitor& monitor = health_.try_emplace(map.id, map.id, health_params_).first->second;
  KeyframeHealth health = measure_keyframe(keyframe, tracked);
  health.map_corrections = map.corrections;
  return monitor.observe_keyframe(health);
}

void Tracking::leave_collapsed_map(const Frame& frame, const CollapseVerdict& verdict) {
  collapse_.reset();
  const uint64_t map_id = atlas_.active_map()->id;
  MapCollapse c;
  c.timestamp = frame.timestamp;
  c.reason = verdict.reason;
  c.map_id = map_id;
  c.depth_ratio = verdict.depth_ratio;
  recorder_.count_collapse(c);
  log::writef(log::Level::info,
              "map %llu collapsing at frame %llu (%s: its points %.1fx closer than the camera's motion explains, at %.3f "
              "of its first second's distance): a new map starts",
              static_cast<unsigned long long>(map_id), static_cast<unsigned long long>(frame.id), c.reason.c_str(),
              verdict.unexplained, c.depth_ratio);
  collapsed_maps_.insert(map_id);
  atlas_.active_map()->collapsed = true;
  health_.erase(map_id);
  // As after a loss, relocalisation into another (sound) map comes first.
  lost_once_ = true;
  lost_frame_id_ = frame.id;
  lost_timestamp_ = frame.timestamp;
  lost_map_id_ = map_id;
  start_new_map();
}

void Tracking::map_merged(const std::shared_ptr<Map>& from, const std::shared_ptr<Map>& into, double scale) {
  rescale_culled_chain(recorder_.reassign_map(from, into, scale), scale);
}

}  // namespace aie::slam
