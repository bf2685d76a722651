#include "aie/slam/module/local_mapping.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "aie/slam/data/keyframe_database.hpp"
#include "aie/slam/data/map.hpp"
#include "aie/slam/feature/orb_matcher.hpp"
#include "aie/slam/geometry/two_view.hpp"
#include "aie/slam/log.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"

namespace aie::slam {

namespace {
constexpr double kMaxCosParallax = 0.9998;  // ORB-SLAM's least parallax of a new point, 1.15 deg
}  // namespace

PointCoverage point_coverage(const Features& features, const std::vector<std::shared_ptr<MapPoint>>& points,
                             const std::vector<bool>* outlier, const KeyFrame* self, int min_observers,
                             uint64_t one_observer_before, bool count_views_without_twin) {
  PointCoverage c;
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& mp = points[i];
    if (!mp || mp->bad || (outlier && (*outlier)[i])) continue;
    ++c.considered;  // a point too few keyframes see makes the view useful
    const int old_views = count_views_without_twin ? mp->old_views_without_twin : 0;
    if (static_cast<int>(mp->observations.size()) + old_views < min_observers) continue;
    const int level = features.keypoints[i].octave;
    int others = old_views;
    bool old_one = old_views > 0;
    for (const auto& [kid, obs] : mp->observations) {
      if (obs.first == self || obs.first->bad) continue;
      if (obs.first->features->keypoints[obs.second].octave > level + 1) continue;
      ++others;
      old_one = old_one || kid < one_observer_before;
      if (others >= min_observers && old_one) break;
    }
    if (others >= min_observers && old_one) ++c.covered;
  }
  return c;
}

bool is_redundant_keyframe(const KeyFrame& keyframe, int min_other_observers, double ratio) {
  return point_coverage(*keyframe.features, keyframe.map_points, nullptr, &keyframe, min_other_observers).exceeds(ratio);
}

LocalMapping::LocalMapping(const Config& config, Atlas& atlas, StepTimes& times, KeyFrameDatabase* database,
                           const aie::place::Vocabulary* vocabulary)
    : config_(config),
      atlas_(atlas),
      times_(times),
      database_(vocabulary ? database : nullptr),
      vocabulary_(vocabulary),
      threaded_(config.threaded && !config.deterministic) {}

LocalMapping::~LocalMapping() { stop(); }

void LocalMapping::start_thread() {
  if (!threaded_ || thread_.joinable()) return;
  {
    MutexLock lock(queue_mutex_);
    thread_running_ = true;
  }
  thread_ = std::thread([this] { run(); });
}

void LocalMapping::insert(const std::shared_ptr<Map>& map, std::initializer_list<std::shared_ptr<KeyFrame>> keyframes) {
  {
    MutexLock lock(queue_mutex_);
    for (const auto& keyframe : keyframes) queue_.push_back({map, keyframe});
    abort_ba_ = true;  // under the lock, so that the job's own pop() cannot clear it afterwards
  }
  queue_cv_.notify_one();
}

bool LocalMapping::idle() const {
  MutexLock lock(queue_mutex_);
  return queue_.empty() && !busy_.load();
}

size_t LocalMapping::queued() const {
  MutexLock lock(queue_mutex_);
  return queue_.size();
}

void LocalMapping::wait_until_idle() {
  if (!threaded_) return;
  MutexLock lock(queue_mutex_);
  while (!((queue_.empty() && !busy_.load()) || !thread_running_)) idle_cv_.wait(lock);
}

bool LocalMapping::pop(Job& job, bool wait) {
  MutexLock lock(queue_mutex_);
  while (wait) {
    if (pause_requested_) {
      paused_ = true;
      pause_cv_.notify_all();
      queue_cv_.wait(lock);
      continue;
    }
    paused_ = false;
    if (!queue_.empty() || stop_requested_) break;
    queue_cv_.wait(lock);
  }
  if (queue_.empty()) return false;  // nothing queued (waiting: stop requested and everything done)
  job = queue_.front();
  queue_.pop_front();
  busy_ = true;
  // An interrupt that came before this job was taken was meant for the previous
  // one; one that comes while it runs (tracking wants a keyframe) must reach its BA.
  abort_ba_ = false;
  return true;
}

void LocalMapping::finish_job() {
  bool now_idle;
  {
    MutexLock lock(queue_mutex_);
    busy_ = false;
    now_idle = queue_.empty();
  }
  if (now_idle) idle_cv_.notify_all();
}

void LocalMapping::process_pending() {
  Job job;
  while (pop(job, false)) {
    process(job);
    finish_job();
  }
}

void LocalMapping::run() {
  Job job;
  while (pop(job, true)) {
    process(job);
    finish_job();
  }
  {
    MutexLock lock(queue_mutex_);
    thread_running_ = false;
  }
  idle_cv_.notify_all();
  pause_cv_.notify_all();
}

void LocalMapping::pause() {
  if (!threaded_) return;
  MutexLock lock(queue_mutex_);
  pause_requested_ = true;
  abort_ba_ = true;
  queue_cv_.notify_all();
  while (!paused_ && thread_running_) pause_cv_.wait(lock);
}

void LocalMapping::resume() {
  {
    MutexLock lock(queue_mutex_);
    pause_requested_ = false;
  }
  queue_cv_.notify_all();
}

void LocalMapping::stop() {
  {
    MutexLock lock(queue_mutex_);
    stop_requested_ = true;
  }
  queue_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  process_pending();  // synchronous mode, or anything queued after the thread left
}

void LocalMapping::process(const Job& job) {
  if (config_.before_keyframe_job) config_.before_keyframe_job();
  Map& map = *job.map;
  KeyFrame& kf = *job.keyframe;
  {
    MapLock lock(map.mutex);
    if (kf.bad) return;
    if (recent_map_ != job.map) {
      recent_points_.clear();
      recent_map_ = job.map;
    }
    cull_recent_points(map, kf);
  }
  index_keyframe(job);
  {
    ScopedStep step(times_, "lm_create_points");
    create_new_points(map, kf);
  }
  // A live camera's local mapping catches up by leaving fusion and BA to the
  // last keyframe queued; on recorded data tracking waits, so each keyframe
  // gets the synchronous mode's whole job.
  const auto more_waiting = [&] { return threaded_ && !config_.wait_for_local_mapping && queued() > 0; };
  if (!more_waiting()) {
    ScopedStep step(times_, "lm_fuse");
    MapLock lock(map.mutex);
    if (!kf.bad) fuse_with_neighbours(map, kf);
  }
  if (!more_waiting()) {
    {
      ScopedStep step(times_, "lm_local_ba");
      local_bundle_adjustment(map, kf);
    }
    ScopedStep step(times_, "lm_cull_keyframes");
    MapLock lock(map.mutex);
    if (!kf.bad) cull_keyframes(map, kf);
  }
  ++processed_;
  if (listener_) listener_(job.map, job.keyframe);
}

void LocalMapping::index_keyframe(const Job& job) {
  if (!database_) return;
  std::shared_ptr<const Features> features;
  {
    MapLock lock(job.map->mutex);
    if (job.keyframe->bad || job.keyframe->words) return;
    features = job.keyframe->features;
  }
  if (!features) return;
  // The words are computed without the lock (the features are immutable), so tracking is not held up.
  ScopedStep step(times_, "lm_keyframe_words");
  std::shared_ptr<const ViewWords> words = compute_words(*vocabulary_, features->descriptors);
  MapLock lock(job.map->mutex);
  if (job.keyframe->bad) return;  // culled meanwhile: its removal from the database must not be undone
  job.keyframe->words = words;
  database_->add(job.map, job.keyframe, words);
}

void LocalMapping::cull_recent_points(Map& map, const KeyFrame& keyframe) {
  for (auto it = recent_points_.begin(); it != recent_points_.end();) {
    MapPoint& p = **it;
    const uint64_t age = keyframe.id - p.first_keyframe_id;
    if (p.bad) {
      it = recent_points_.erase(it);
    } else if (p.found_ratio() < 0.25) {
      map.erase_point(&p);
      it = recent_points_.erase(it);
    } else if (age >= 2 && p.observations.size() <= 2) {
      map.erase_point(&p);
      it = recent_points_.erase(it);
    } else if (age >= 3) {
      it = recent_points_.erase(it);  // survived probation
    } else {
      ++it;
    }
  }
}

void LocalMapping::create_new_points(Map& map, KeyFrame& kf) {
  std::vector<KeyFrame*> neighbours;
  bool coarse_start = false;
  {
    MapLock lock(map.mutex);
    if (kf.bad) return;
    neighbours = kf.best_covisibles(20);
    coarse_start = map.coarse_start;
  }
  const CameraGeometry& cam = *kf.camera;
  const ScalePyramid& pyr = *kf.pyramid;
  const Eigen::Matrix3d K_inv = cam.K.inverse();
  const double ratio_factor = 1.5 * pyr.scale_factor;
  // Least parallax of a new point by the coarser keypoint's level, as cosines.
  const double min_parallax = std::acos(kMaxCosParallax);
  std::vector<double> max_cos(pyr.scale.size(), kMaxCosParallax);
  if (coarse_start && config_.coarse_start_parallax_power > 0)
    for (size_t l = 0; l < max_cos.size(); ++l)
      max_cos[l] = std::cos(std::min(min_parallax * std::pow(pyr.scale[l], config_.coarse_start_parallax_power), M_PI / 2));
  for (KeyFrame* nb : neighbours) {
    // One neighbour per lock so tracking can run in between.
    MapLock lock(map.mutex);
    if (kf.bad || nb->bad) continue;
    const Eigen::Isometry3d T1 = kf.T_cw, T2 = nb->T_cw;
    const Eigen::Vector3d C1 = kf.camera_center(), C2 = nb->camera_center();
    const double baseline = (C2 - C1).norm();
    const double depth2 = nb->median_depth();
    if (depth2 <= 0 || baseline / depth2 < 0.01) continue;
    const Eigen::Isometry3d T12 = T1 * T2.inverse();
    const Eigen::Vector3d t = T12.translation();
    Eigen::Matrix3d tx;
    tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
    const Eigen::Matrix3d F12 = K_inv.transpose() * tx * T12.rotation() * K_inv;
    const auto pairs = search_for_triangulation(kf, *nb, F12);
    Eigen::Matrix<double, 3, 4> P1, P2;
    P1 = cam.K * T1.matrix().topRows<3>();
    P2 = cam.K * T2.matrix().topRows<3>();
    const Features& f1 = *kf.features;
    const Features& f2 = *nb->features;
    for (const auto& [i1, i2] : pairs) {
      const Eigen::Vector2d& x1 = f1.undistorted[i1];
      const Eigen::Vector2d& x2 = f2.undistorted[i2];
      const Eigen::Vector3d ray1 = T1.rotation().transpose() * cam.unproject_normalized(x1);
      const Eigen::Vector3d ray2 = T2.rotation().transpose() * cam.unproject_normalized(x2);
      const double cos_rays = ray1.dot(ray2) / (ray1.norm() * ray2.norm());
      const int l1 = f1.keypoints[i1].octave, l2 = f2.keypoints[i2].octave;
      if (!(cos_rays > 0 && cos_rays < max_cos[std::max(l1, l2)])) continue;
      const auto X = triangulate(P1, P2, x1, x2);
      if (!X) continue;
      const Eigen::Vector3d p1 = T1 * *X, p2 = T2 * *X;
      if (p1.z() <= 0 || p2.z() <= 0) continue;
      if ((cam.project(p1) - x1).squaredNorm() > kChi2Mono * pyr.sigma2[l1]) continue;
      if ((cam.project(p2) - x2).squaredNorm() > kChi2Mono * pyr.sigma2[l2]) continue;
      const double d1 = (*X - C1).norm(), d2 = (*X - C2).norm();
      if (d1 <= 0 || d2 <= 0) continue;
      const double ratio_dist = d2 / d1, ratio_octave = pyr.scale[l1] / pyr.scale[l2];
      if (ratio_dist * ratio_factor < ratio_octave || ratio_dist > ratio_octave * ratio_factor) continue;
      auto mp = std::make_shared<MapPoint>(atlas_.next_point_id(), map.id, *X, &kf);
      kf.map_points[i1] = mp;
      nb->map_points[i2] = mp;
      mp->add_observation(&kf, i1);
      mp->add_observation(nb, i2);
      mp->compute_distinctive_descriptor();
      mp->update_normal_and_depth();
      map.add_point(mp);
      recent_points_.push_back(mp);
    }
  }
  MapLock lock(map.mutex);
  if (!kf.bad) kf.update_connections();
}

void LocalMapping::fuse_with_neighbours(Map& map, KeyFrame& kf) {
  std::vector<KeyFrame*> targets;
  kf.marked_for_fuse = kf.id;
  for (KeyFrame* nb : kf.best_covisibles(20)) {
    if (nb->marked_for_fuse == kf.id) continue;
    nb->marked_for_fuse = kf.id;
    targets.push_back(nb);
    for (KeyFrame* second : nb->best_covisibles(5)) {
      if (second->marked_for_fuse == kf.id) continue;
      second->marked_for_fuse = kf.id;
      targets.push_back(second);
    }
  }
  // This keyframe's points into the neighbours...
  const uint64_t window = static_cast<uint64_t>(std::max(0, config_.local_ba_window));
  std::vector<MapPoint*> unmatched;
  for (KeyFrame* target : targets) {
    std::vector<std::shared_ptr<MapPoint>> points;
    for (const auto& mp : kf.map_points)
      if (mp && !mp->bad) points.push_back(mp);
    // A keyframe older than the local BA window that views this keyframe's
    // own new point without a twin for it: the point's ground was seen before.
    const bool old_target = target->id + window < kf.id;
    unmatched.clear();
    fuse(map, *target, points, 3.0, old_target ? &unmatched : nullptr);
    for (MapPoint* mp : unmatched)
      if (!mp->bad && mp->first_keyframe_id == kf.id) ++mp->old_views_without_twin;
  }
  // ...and the neighbours' points into this keyframe.
  std::vector<std::shared_ptr<MapPoint>> candidates;
  for (KeyFrame* target : targets)
    for (const auto& mp : target->map_points) {
      if (!mp || mp->bad || mp->marked_for_fuse == kf.id) continue;
      mp->marked_for_fuse = kf.id;
      candidates.push_back(mp);
    }
  fuse(map, kf, candidates);
  for (const auto& mp : kf.map_points)
    if (mp && !mp->bad) {
      mp->compute_distinctive_descriptor();
      mp->update_normal_and_depth();
    }
  kf.update_connections();
}

void LocalMapping::local_bundle_adjustment(Map& map, KeyFrame& kf) {
  BundleAdjuster ba;
  const auto t0 = std::chrono::steady_clock::now();
  {
    MapLock lock(map.mutex);
    if (kf.bad || map.keyframes().size() < 2) return;
    ba.collect_local(map, kf, ++ba_mark_ + (uint64_t{1} << 40), config_.local_ba_window);
  }
  const auto t1 = std::chrono::steady_clock::now();
  // Without the lock: tracking goes on, and may cut the BA short for a new keyframe.
  const bool complete = ba.solve(5, config_.local_ba_iterations, threaded_ ? &abort_ba_ : nullptr);
  if (!complete) ++ba_aborted_;
  const auto t2 = std::chrono::steady_clock::now();
  MapLock lock(map.mutex);
  ba.apply(map);
  if (log::enabled(log::Level::debug)) {
    const auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
    log::writef(log::Level::debug,
                "local BA kf %llu: %zu keyframes %zu points %zu observations, collect %.1f solve %.1f apply %.1f ms%s",
                static_cast<unsigned long long>(kf.id), ba.keyframe_count(), ba.point_count(), ba.observation_count(),
                ms(t0, t1), ms(t1, t2), ms(t2, std::chrono::steady_clock::now()), complete ? "" : " (cut short)");
  }
}

void LocalMapping::cull_keyframes(Map& map, KeyFrame& kf) {
  for (KeyFrame* candidate : kf.best_covisibles(-1)) {
    if (candidate->id == map.origin_keyframe_id || candidate->bad) continue;
    if (!is_redundant_keyframe(*candidate)) continue;
    map.erase_keyframe(candidate);
    if (database_ && candidate->bad) database_->erase(candidate->id);
  }
}

}  // namespace aie::slam
