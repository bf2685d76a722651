#include "aie/slam/module/loop_closing.hpp"

#include "aie/slam/data/map.hpp"
#include "aie/slam/log.hpp"
#include "aie/slam/module/local_mapping.hpp"
#include "aie/slam/module/map_merge.hpp"

namespace aie::slam {

namespace {

LoopDetectorParams detector_params(const Config& config, bool other_maps) {
  LoopDetectorParams p;
  p.seed = config.seed;
  p.other_maps = other_maps;
  return p;
}

}  // namespace

LoopClosing::LoopClosing(const Config& config, StepTimes& times, KeyFrameDatabase& database,
                         LocalMapping& local_mapping, Atlas& atlas, MergeListener merge_listener)
    : config_(config),
      times_(times),
      local_mapping_(local_mapping),
      database_(database),
      atlas_(atlas),
      merge_listener_(std::move(merge_listener)),
      detector_(database, detector_params(config, false), times),
      merge_detector_(database, detector_params(config, true), times),
      merging_(config.map_merging),
      threaded_(config.threaded && !config.deterministic),
      global_ba_(config, times, local_mapping) {}

LoopClosing::~LoopClosing() { stop(); }

void LoopClosing::start_thread() {
  if (!threaded_ || thread_.joinable()) return;
  thread_ = std::thread([this] { run(); });
}

void LoopClosing::insert(const std::shared_ptr<Map>& map, const std::shared_ptr<KeyFrame>& keyframe) {
  {
    MutexLock lock(queue_mutex_);
    queue_.push_back({map, keyframe});
  }
  queue_cv_.notify_one();
}

bool LoopClosing::pop(Job& job, bool wait) {
  MutexLock lock(queue_mutex_);
  if (wait)
    while (queue_.empty() && !stop_requested_) queue_cv_.wait(lock);
  if (queue_.empty()) return false;
  job = queue_.front();
  queue_.pop_front();
  return true;
}

void LoopClosing::process_pending() {
  Job job;
  while (pop(job, false)) process(job);
}

void LoopClosing::run() {
  Job job;
  while (pop(job, true)) process(job);
}

void LoopClosing::stop() {
  {
    MutexLock lock(queue_mutex_);
    stop_requested_ = true;
  }
  queue_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  process_pending();
  global_ba_.stop(false);
}

std::vector<LoopClosure> LoopClosing::loops() const {
  MutexLock lock(loops_mutex_);
  return loops_;
}

std::vector<MapMerge> LoopClosing::merges() const {
  MutexLock lock(loops_mutex_);
  return merges_;
}

std::vector<GlobalBundleAdjustment> LoopClosing::global_bas() const { return global_ba_.events(); }

void LoopClosing::process(const Job& queued) {
  Job job = queued;
  // Its map merged into another since it was queued: the keyframe is there now.
  for (auto it = merged_into_.find(job.map->id); it != merged_into_.end(); it = merged_into_.find(job.map->id))
    job.map = it->second;
  if (merging_ && atlas_.map_count() > 1 && try_merge(job)) return;
  std::optional<LoopMatch> loop;
  {
    ScopedStep step(times_, "loop_detect");
    loop = detector_.detect(job.map, job.keyframe);
  }
  const LoopDetection& d = detector_.last();
  if (d.refused_as_implausible) ++refused_;
  if (d.candidates > 0 && log::enabled(log::Level::debug))
    log::writef(log::Level::debug, "loop query kf %llu: %d candidates, %d consistent, best Sim(3) %d inliers%s",
                static_cast<unsigned long long>(job.keyframe->id), d.candidates, d.consistent, d.best_sim3_inliers,
                d.refused_as_implausible ? ", refused by the drift bound" : "");
  if (!loop) return;
  // A global BA still running on this map is of the map before this loop:
  // stopped, and one started after the correction (one of another map ends
  // and is applied first).
  global_ba_.stop_before_moving(job.map.get());
  ScopedStep step(times_, "loop_correct");
  // Local mapping stops between two keyframes: a local BA it solved from a
  // copy made before the correction would write the old poses back.
  local_mapping_.pause();
  LoopClosure closure;
  {
    MapLock lock(job.map->mutex);
    const LoopCorrection c = correct_loop(*job.map, *job.keyframe, *loop, loop_edges_[job.map->id]);
    closure.timestamp = job.keyframe->timestamp;
    closure.keyframe_id = job.keyframe->id;
    closure.loop_keyframe_id = loop->loop_keyframe->id;
    closure.map_id = job.map->id;
    closure.inliers = loop->sim3_inliers;
    closure.matches = loop->matches_total;
    closure.scale = loop->S_cw.s;
    closure.points_fused = c.points_fused;
    log::writef(log::Level::info,
                "loop closed: keyframe %llu with %llu (map %llu), %d Sim(3) inliers, %d matches, scale %.3f, "
                "%d keyframes moved, %d points fused, %d loop edges",
                static_cast<unsigned long long>(closure.keyframe_id),
                static_cast<unsigned long long>(closure.loop_keyframe_id),
                static_cast<unsigned long long>(closure.map_id), closure.inliers, closure.matches, closure.scale,
                c.keyframes_moved, c.points_fused, c.new_loop_edges);
  }
  local_mapping_.resume();
  detector_.loop_closed(job.keyframe->id);
  {
    MutexLock lock(loops_mutex_);
    loops_.push_back(closure);
  }
  if (config_.loop_global_ba) global_ba_.start(job.map, closure.timestamp);
}

bool LoopClosing::try_merge(const Job& job) {
  std::optional<LoopMatch> match;
  {
    ScopedStep step(times_, "merge_detect");
    match = merge_detector_.detect(job.map, job.keyframe);
  }
  const LoopDetection& d = merge_detector_.last();
  if (d.candidates > 0 && log::enabled(log::Level::debug))
    log::writef(log::Level::debug, "merge query kf %llu: %d candidates, %d consistent, best Sim(3) %d inliers%s%s",
                static_cast<unsigned long long>(job.keyframe->id), d.candidates, d.consistent, d.best_sim3_inliers,
                d.refused_as_implausible ? ", refused by " : "", d.refused_as_implausible ? d.refusal : "");
  if (d.refused_as_implausible) ++merges_refused_;
  if (!match) return false;
  const std::shared_ptr<Map>& other = match->loop_map;
  // Only into the map tracking is in: the other map's keyframes are moved,
  // and tracking must not be in them.
  if (!other || other == job.map || atlas_.active_map() != job.map) return false;
  // A global BA still running on one of the two maps is of the maps before
  // the merge.
  const bool ba_aborted = global_ba_.stop_before_moving(job.map.get(), other.get());
  ScopedStep step(times_, "merge_correct");
  // As for a loop: local mapping stops between two keyframes, so no BA copied
  // out before the merge writes the old poses back.
  local_mapping_.pause();
  MapMerge merge;
  bool merged = false;
  {
    MapPairLock both(job.map->mutex, job.map->id, other->mutex, other->id);
    if (!job.keyframe->bad && !match->loop_keyframe->bad && atlas_.active_map() == job.map) {
      LoopEdges& edges = loop_edges_[job.map->id];
      if (auto it = loop_edges_.find(other->id); it != loop_edges_.end()) {
        edges.insert(it->second.begin(), it->second.end());
        loop_edges_.erase(it);
      }
      const MapMergeResult r = merge_maps(*job.map, *other, *job.keyframe, *match, edges);
      database_.reassign(other->id, job.map);
      if (merge_listener_) merge_listener_(other, job.map, r.scale);
      atlas_.remove_map(other);
      merged_into_[other->id] = job.map;
      merged = true;
      merge.timestamp = job.keyframe->timestamp;
      merge.keyframe_id = job.keyframe->id;
      merge.merge_keyframe_id = match->loop_keyframe->id;
      merge.map_id = job.map->id;
      merge.merged_map_id = other->id;
      merge.inliers = match->sim3_inliers;
      merge.matches = match->matches_total;
      merge.scale = r.scale;
      merge.keyframes_moved = r.keyframes_moved;
      merge.points_fused = r.points_fused;
      log::writef(log::Level::info,
                  "maps merged: keyframe %llu (map %llu) with %llu (map %llu), %d Sim(3) inliers, %d matches, scale "
                  "%.3f, %d keyframes and %d points moved, %d points fused, %d keyframes welded",
                  static_cast<unsigned long long>(merge.keyframe_id), static_cast<unsigned long long>(merge.map_id),
                  static_cast<unsigned long long>(merge.merge_keyframe_id),
                  static_cast<unsigned long long>(merge.merged_map_id), merge.inliers, merge.matches, merge.scale,
                  r.keyframes_moved, r.points_moved, r.points_fused, r.welded_keyframes);
    }
  }
  local_mapping_.resume();
  if (!merged) {
    // Nothing moved after all: the loop's BA was not stale, so it runs again
    // (or the map would keep the essential graph's correction alone).
    if (ba_aborted) global_ba_.restart_aborted();
    return false;
  }
  // The seam is fresh: neither a loop nor another merge at the next keyframes.
  detector_.loop_closed(job.keyframe->id);
  merge_detector_.loop_closed(job.keyframe->id);
  MutexLock lock(loops_mutex_);
  merges_.push_back(merge);
  return true;
}

}  // namespace aie::slam
