// Loop closing, the third thread (ORB-SLAM's LoopClosing): local mapping
// hands it every keyframe it has processed; it looks for a place of another
// map of the atlas (LoopDetector in merge mode) and merges that map into the
// keyframe's (merge_maps), or else for a loop in the keyframe's map
// (LoopDetector) and corrects it (correct_loop), either with local
// mapping stopped between keyframes and the map's mutex held, so that no BA
// copied out before the correction writes stale poses back and tracking sees
// the map either before or after it. After a loop, a global BA
// (Config::loop_global_ba, GlobalBaRunner) in a thread of its own while
// tracking and local mapping go on; the next loop or merge stops it first
// (ORB-SLAM's mbStopGBA). Synchronous (process_pending), the global BA too,
// in the deterministic mode, as local mapping is.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <thread>
#include <vector>

#include "aie/slam/config.hpp"
#include "aie/slam/data/map_lock.hpp"
#include "aie/slam/module/global_ba.hpp"
#include "aie/slam/module/loop_correction.hpp"
#include "aie/slam/module/loop_detector.hpp"
#include "aie/slam/system.hpp"
#include "aie/slam/thread_annotations.hpp"
#include "aie/slam/timing.hpp"

namespace aie::slam {

class LocalMapping;
class KeyFrameDatabase;
class Atlas;

class LoopClosing {
 public:
  // Called when map `from` has been merged into `into`, with both maps'
  // mutexes held; `scale` takes `from`'s lengths into `into`'s. Tracking's
  // records of `from` follow (Tracking::map_merged).
  using MergeListener =
      std::function<void(const std::shared_ptr<Map>& from, const std::shared_ptr<Map>& into, double scale)>;

  // `atlas` and `merge_listener` serve map merging (Config::map_merging).
  LoopClosing(const Config& config, StepTimes& times, KeyFrameDatabase& database, LocalMapping& local_mapping,
              Atlas& atlas, MergeListener merge_listener = {});
  ~LoopClosing();  // stop()

  void start_thread() AIE_EXCLUDES(queue_mutex_);  // no-op in synchronous mode
  // A keyframe local mapping has finished with (any thread).
  void insert(const std::shared_ptr<Map>& map, const std::shared_ptr<KeyFrame>& keyframe) AIE_EXCLUDES(queue_mutex_);
  // Synchronous mode: looks for loops at every queued keyframe, in order.
  void process_pending() AIE_EXCLUDES(map_data, queue_mutex_);
  // Processes what is queued, then joins the thread, and the global BA's
  // once it has finished (not aborted: with no final BA its result is the
  // map's). Idempotent.
  void stop() AIE_EXCLUDES(map_data, queue_mutex_);
  // Counts the frames tracking has taken (GlobalBundleAdjustment::frames_during);
  // set before the thread starts.
  void set_frame_counter(const std::atomic<uint64_t>* frames) { global_ba_.set_frame_counter(frames); }

  std::vector<LoopClosure> loops() const AIE_EXCLUDES(loops_mutex_);
  std::vector<MapMerge> merges() const AIE_EXCLUDES(loops_mutex_);
  std::vector<GlobalBundleAdjustment> global_bas() const;
  // Loops refused by the drift bound (LoopDetectorParams::max_shift_of_path).
  int refused() const { return refused_.load(); }
  // Merges refused by the motion check (LoopDetectorParams::max_gap_speed_factor).
  int merges_refused() const { return merges_refused_.load(); }

 private:
  struct Job {
    std::shared_ptr<Map> map;
    std::shared_ptr<KeyFrame> keyframe;
  };
  void run() AIE_EXCLUDES(map_data, queue_mutex_);
  bool pop(Job& job, bool wait) AIE_EXCLUDES(queue_mutex_);
  void process(const Job& job) AIE_EXCLUDES(map_data);
  // Looks for the keyframe in the other maps and merges the one found; true
  // when it merged.
  bool try_merge(const Job& job) AIE_EXCLUDES(map_data);

  Config config_;
  StepTimes& times_;
  LocalMapping& local_mapping_;
  KeyFrameDatabase& database_;
  Atlas& atlas_;
  MergeListener merge_listener_;
  LoopDetector detector_;
  LoopDetector merge_detector_;  // merge mode (LoopDetectorParams::other_maps)
  bool merging_;
  // Maps merged away -> the map they went into: a keyframe queued before
  // its map was merged is looked up in the merged one.
  std::map<uint64_t, std::shared_ptr<Map>> merged_into_;
  bool threaded_;
  mutable Mutex queue_mutex_;  // a leaf: nothing is locked under it
  std::condition_variable_any queue_cv_;
  std::deque<Job> queue_ AIE_GUARDED_BY(queue_mutex_);
  bool stop_requested_ AIE_GUARDED_BY(queue_mutex_) = false;
  std::thread thread_;
  std::map<uint64_t, LoopEdges> loop_edges_;  // per map id; the loop thread's own
  mutable Mutex loops_mutex_;
  std::vector<LoopClosure> loops_ AIE_GUARDED_BY(loops_mutex_);
  std::vector<MapMerge> merges_ AIE_GUARDED_BY(loops_mutex_);
  std::atomic<int> refused_{0};
  std::atomic<int> merges_refused_{0};
  // Started and stopped by the loop thread only (by the caller's after that
  // thread has ended, in stop()), so never two at once: the global BA and a
  // correction never pause local mapping together.
  GlobalBaRunner global_ba_;
};

}  // namespace aie::slam
