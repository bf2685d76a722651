#include "aie/slam/module/global_ba.hpp"

#include <chrono>

#include "aie/slam/data/map.hpp"
#include "aie/slam/log.hpp"
#include "aie/slam/module/local_mapping.hpp"
#include "aie/slam/module/loop_correction.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"

namespace aie::slam {

namespace {

// The final BA's passes, with ORB-SLAM's 10 iterations after the robust ones.
constexpr int kGlobalBaRobustIterations = 5;
constexpr int kGlobalBaIterations = 10;

}  // namespace

GlobalBaRunner::GlobalBaRunner(const Config& config, StepTimes& times, LocalMapping& local_mapping)
    : config_(config), times_(times), local_mapping_(local_mapping), threaded_(config.threaded && !config.deterministic) {}

GlobalBaRunner::~GlobalBaRunner() { stop(false); }

void GlobalBaRunner::start(const std::shared_ptr<Map>& map, double timestamp) {
  stop(true);
  last_aborted_ = false;
  if (!threaded_) {
    run(map, timestamp);
    return;
  }
  map_ = map;
  timestamp_ = timestamp;
  {
    MutexLock lock(events_mutex_);
    events_before_ = events_.size();
  }
  abort_ = false;  // the previous BA's thread has been joined: nothing reads it
  thread_ = std::thread([this, map, timestamp] { run(map, timestamp); });
}

bool GlobalBaRunner::stop(bool abort) {
  if (!thread_.joinable()) return false;
  if (abort) {
    {
      // Under the hold's mutex, so that a BA held for a test sees it (hold()).
      MutexLock lock(hold_mutex_);
      abort_ = true;
    }
    hold_cv_.notify_all();
  }
  thread_.join();
  // Its event says whether the flag came in time (none: skipped by size).
  MutexLock lock(events_mutex_);
  last_aborted_ = abort && events_.size() > events_before_ && events_.back().aborted;
  return last_aborted_;
}

bool GlobalBaRunner::stop_before_moving(const Map* moving, const Map* also) {
  if (!thread_.joinable()) return false;
  const Map* running = map_.get();
  return stop(running == moving || (also && running == also));
}

void GlobalBaRunner::restart_aborted() {
  if (!last_aborted_ || !map_) return;
  const std::shared_ptr<Map> map = map_;  // start() sets map_ again
  start(map, timestamp_);
}

std::vector<GlobalBundleAdjustment> GlobalBaRunner::events() const {
  MutexLock lock(events_mutex_);
  return events_;
}

void GlobalBaRunner::hold_at(HoldPoint point) {
  MutexLock lock(hold_mutex_);
  hold_point_ = point;
  held_ = released_ = false;
}

void GlobalBaRunner::wait_until_held() {
  MutexLock lock(hold_mutex_);
  while (!held_) hold_cv_.wait(lock);
}

void GlobalBaRunner::release() {
  {
    MutexLock lock(hold_mutex_);
    released_ = true;
  }
  hold_cv_.notify_all();
}

void GlobalBaRunner::hold(HoldPoint point) {
  if (!threaded_) return;  // nobody else could release it
  MutexLock lock(hold_mutex_);
  if (hold_point_ != point) return;
  held_ = true;
  hold_cv_.notify_all();
  while (!released_ && !abort_) hold_cv_.wait(lock);
  hold_point_ = HoldPoint::none;  // once: the next BA runs through
}

void GlobalBaRunner::run(const std::shared_ptr<Map>& map, double timestamp) {
  ScopedStep step(times_, "global_ba");
  const auto start = std::chrono::steady_clock::now();
  const uint64_t frames_at_start = frames_ ? frames_->load() : 0;
  GlobalBundleAdjustment event;
  event.timestamp = timestamp;
  event.map_id = map->id;
  BundleAdjuster ba;
  uint64_t corrections = 0;
  {
    MapLock lock(map->mutex);
    const size_t n = map->keyframes().size();
    // As the final BA: its memory grows with the map.
    if (n < 3 || n > static_cast<size_t>(config_.final_ba_max_keyframes)) return;
    ba.collect_global(*map);
    corrections = map->corrections;
  }
  event.keyframes = static_cast<int>(ba.keyframe_count());
  event.points = static_cast<int>(ba.point_count());
  hold(HoldPoint::before_solve);
  // Solved from the copy with no lock held: tracking and local mapping go on.
  bool done = ba.solve(kGlobalBaRobustIterations, kGlobalBaIterations, &abort_);
  hold(HoldPoint::before_update);
  if (done) {
    // As for a loop: no local BA copied out before the update writes old poses back.
    local_mapping_.pause();
    {
      MapLock lock(map->mutex);
      // Nothing but this BA may have moved the map since the copy (a loop or
      // a merge stops it first); the check keeps it so.
      done = !abort_ && map->corrections == corrections;
      if (done) {
        const GlobalBaUpdate u = apply_global_ba(*map, ba);
        event.keyframes_propagated = u.keyframes_propagated;
        event.points_propagated = u.points_propagated;
      }
    }
    local_mapping_.resume();
  }
  event.aborted = !done;
  event.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  event.frames_during = frames_ ? static_cast<int>(frames_->load() - frames_at_start) : 0;
  log::writef(log::Level::info,
              "global BA after the loop at %.3f s (map %llu) %s: %d keyframes, %d points, %.2f s, %d keyframes and %d "
              "points added meanwhile moved, %d frames tracked meanwhile",
              timestamp, static_cast<unsigned long long>(event.map_id), done ? "applied" : "aborted", event.keyframes,
              event.points, event.seconds, event.keyframes_propagated, event.points_propagated, event.frames_during);
  MutexLock lock(events_mutex_);
  events_.push_back(event);
}

}  // namespace aie::slam
