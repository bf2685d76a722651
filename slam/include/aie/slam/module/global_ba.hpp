// The global BA after a loop (ORB-SLAM's RunGlobalBundleAdjustment), apart
// from the loop thread that starts it: the map copied under its mutex, solved
// with no lock held while tracking and local mapping go on, then written back
// with local mapping paused (apply_global_ba), or dropped when a new loop or
// merge stopped it (the abort flag, ORB-SLAM's mbStopGBA) or moved the map
// meanwhile (Map::corrections). Threaded: in a thread of its own; synchronous
// (at once, in the caller's thread) in the deterministic mode, as local
// mapping is. Either every pose and point of the map is the BA's or none is.
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <thread>
#include <vector>

#include "aie/slam/config.hpp"
#include "aie/slam/data/map_lock.hpp"
#include "aie/slam/system.hpp"
#include "aie/slam/thread_annotations.hpp"
#include "aie/slam/timing.hpp"

namespace aie::slam {

class LocalMapping;
class Map;

class GlobalBaRunner {
 public:
  GlobalBaRunner(const Config& config, StepTimes& times, LocalMapping& local_mapping);
  ~GlobalBaRunner();  // stop(false)

  // Counts the frames tracking has taken (GlobalBundleAdjustment::frames_during).
  void set_frame_counter(const std::atomic<uint64_t>* frames) { frames_ = frames; }

  // After a loop in `map` at the keyframe of `timestamp`: stops the one still
  // running (aborted), then a BA over the whole map. start() and stop() come
  // from one thread at a time (the loop thread, then shutdown's), and never
  // with local mapping paused by the caller: the BA pauses it to write back.
  void start(const std::shared_ptr<Map>& map, double timestamp) AIE_EXCLUDES(map_data, hold_mutex_);
  // Joins the running BA, aborting it first when `abort` (a new loop or merge
  // is about to move the map: its result would be of the map before).
  // Without `abort` it runs to its end and is applied. No-op when none runs.
  // True when it aborted one (it had not been applied yet).
  bool stop(bool abort) AIE_EXCLUDES(map_data, hold_mutex_, events_mutex_);
  // Before a correction moves `moving` (a loop's map; a merge's two maps as
  // `moving` and `also`): a BA of one of them is aborted, as stop(true); a BA
  // of another map runs to its end and is applied, since nothing moves its
  // map (a loop in a new map after tracking left the BA's one). True when it
  // aborted one.
  bool stop_before_moving(const Map* moving, const Map* also = nullptr)
      AIE_EXCLUDES(map_data, hold_mutex_, events_mutex_);
  // Starts again the BA that stop() last aborted, for a caller whose
  // correction did not happen after all (a merge refused under the lock).
  void restart_aborted() AIE_EXCLUDES(map_data, hold_mutex_, events_mutex_);

  // Every BA started (none skipped by size), in order, aborted ones too.
  std::vector<GlobalBundleAdjustment> events() const AIE_EXCLUDES(events_mutex_);

  // For tests only: the next threaded BA stops at `point` until release(),
  // or until stop(true) aborts it, so that a test can put a correction or an
  // abort where a real run only gets one by chance (between the copy and the
  // update). Once: the BA after it runs through.
  enum class HoldPoint { none, before_solve, before_update };
  void hold_at(HoldPoint point) AIE_EXCLUDES(hold_mutex_);
  // Blocks until the running BA has reached the hold point.
  void wait_until_held() AIE_EXCLUDES(hold_mutex_);
  void release() AIE_EXCLUDES(hold_mutex_);

 private:
  void run(const std::shared_ptr<Map>& map, double timestamp) AIE_EXCLUDES(map_data, hold_mutex_);
  void hold(HoldPoint point) AIE_EXCLUDES(hold_mutex_);

  Config config_;
  StepTimes& times_;
  LocalMapping& local_mapping_;
  bool threaded_;
  std::thread thread_;
  // The running (or last) BA's map and loop, and the events before it.
  std::shared_ptr<Map> map_;
  double timestamp_ = 0;
  size_t events_before_ = 0;
  bool last_aborted_ = false;  // by the last stop()
  std::atomic<bool> abort_{false};
  const std::atomic<uint64_t>* frames_ = nullptr;
  mutable Mutex events_mutex_;
  std::vector<GlobalBundleAdjustment> events_ AIE_GUARDED_BY(events_mutex_);
  Mutex hold_mutex_;  // a leaf
  std::condition_variable_any hold_cv_;
  HoldPoint hold_point_ AIE_GUARDED_BY(hold_mutex_) = HoldPoint::none;
  bool held_ AIE_GUARDED_BY(hold_mutex_) = false;
  bool released_ AIE_GUARDED_BY(hold_mutex_) = false;
};

}  // namespace aie::slam
