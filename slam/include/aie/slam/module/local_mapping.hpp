// Local mapping: new points by triangulation with covisible keyframes,
// duplicate fusion, local BA and culling of weak points and redundant
// keyframes. Runs in its own thread fed by a condition-variable queue, or
// synchronously (deterministic mode) through process_pending().
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <initializer_list>
#include <list>
#include <memory>
#include <thread>
#include <vector>

#include "aie/place/vocabulary.hpp"
#include "aie/slam/config.hpp"
#include "aie/slam/data/map_lock.hpp"
#include "aie/slam/thread_annotations.hpp"
#include "aie/slam/timing.hpp"

namespace aie::slam {

class KeyFrame;
class MapPoint;
struct Features;
class Map;
class Atlas;
class KeyFrameDatabase;

// How many of a view's points (those not flagged as outliers) are covered:
// seen by at least `min_observers` keyframes other than `self` at the same or
// a finer scale (keypoint level + 1), one of them with an id below
// `one_observer_before` (by default any). With `count_views_without_twin`,
// the old keyframes that view a point without a twin of it
// (MapPoint::old_views_without_twin) count as old observers too. Caller
// holds the map mutex.
struct PointCoverage {
  int considered = 0;
  int covered = 0;
  bool exceeds(double ratio) const { return considered > 0 && covered > ratio * considered; }
};
PointCoverage point_coverage(const Features& features, const std::vector<std::shared_ptr<MapPoint>>& points,
                             const std::vector<bool>* outlier, const KeyFrame* self, int min_observers,
                             uint64_t one_observer_before = ~uint64_t{0}, bool count_views_without_twin = false)
    AIE_REQUIRES(map_data);

// Keyframes that must also see a point for it to count as covered (ORB-SLAM's culling rule).
constexpr int kCoveringKeyframes = 3;

// A keyframe is redundant when more than `ratio` of its points are covered by
// `min_other_observers` other keyframes. Caller holds the map mutex.
bool is_redundant_keyframe(const KeyFrame& keyframe, int min_other_observers = kCoveringKeyframes, double ratio = 0.9)
    AIE_REQUIRES(map_data);

class LocalMapping {
 public:
  // With a database (and its vocabulary), every keyframe taken gets its words
  // and is indexed, and every keyframe culled is removed from it.
  LocalMapping(const Config& config, Atlas& atlas, StepTimes& times, KeyFrameDatabase* database = nullptr,
               const aie::place::Vocabulary* vocabulary = nullptr);
  ~LocalMapping();  // stop()

  void start_thread() AIE_EXCLUDES(queue_mutex_);  // no-op in synchronous mode
  // Queues keyframes (already in `map`, observations registered), in order and
  // at once: the initial pair must not have the first one's BA cut short by
  // the second's arrival.
  void insert(const std::shared_ptr<Map>& map, std::initializer_list<std::shared_ptr<KeyFrame>> keyframes)
      AIE_EXCLUDES(queue_mutex_);
  // Synchronous mode: processes everything queued, in order.
  void process_pending() AIE_EXCLUDES(map_data, queue_mutex_);
  // True when nothing is queued or being processed.
  bool idle() const AIE_EXCLUDES(queue_mutex_);
  size_t queued() const AIE_EXCLUDES(queue_mutex_);
  // Blocks until idle() (returns at once in synchronous mode). The caller must
  // not hold the map mutex: local mapping needs it to finish.
  void wait_until_idle() AIE_EXCLUDES(map_data, queue_mutex_);
  // Threaded mode: cuts the running local BA short (tracking wants to insert a
  // keyframe). Inserting a keyframe does the same.
  void interrupt_ba() { abort_ba_ = true; }
  // Processes what is queued, then joins the thread. Idempotent.
  void stop() AIE_EXCLUDES(map_data, queue_mutex_);
  // Threaded mode: cuts the running local BA short and blocks until local
  // mapping is between two keyframes (or its thread has ended), where it
  // stays until resume(); loop correction moves the map meanwhile
  // (ORB-SLAM's RequestStop). Synchronous mode: returns at once.
  void pause() AIE_EXCLUDES(map_data, queue_mutex_);
  void resume() AIE_EXCLUDES(queue_mutex_);
  // Called with every keyframe once it is processed (loop closing's queue);
  // set before the thread starts.
  using KeyframeListener = std::function<void(const std::shared_ptr<Map>&, const std::shared_ptr<KeyFrame>&)>;
  void set_keyframe_listener(KeyframeListener listener) { listener_ = std::move(listener); }

  int keyframes_processed() const { return processed_.load(); }
  int local_ba_aborted() const { return ba_aborted_.load(); }

 private:
  struct Job {
    std::shared_ptr<Map> map;
    std::shared_ptr<KeyFrame> keyframe;
  };
  void run() AIE_EXCLUDES(map_data, queue_mutex_);
  // Takes the next job; false: none (and, waiting, stop requested).
  bool pop(Job& job, bool wait) AIE_EXCLUDES(queue_mutex_);
  void finish_job() AIE_EXCLUDES(queue_mutex_);  // clears busy_, wakes wait_until_idle()
  void process(const Job& job) AIE_EXCLUDES(map_data);
  void index_keyframe(const Job& job) AIE_EXCLUDES(map_data);
  void cull_recent_points(Map& map, const KeyFrame& keyframe) AIE_REQUIRES(map_data);
  void create_new_points(Map& map, KeyFrame& keyframe) AIE_EXCLUDES(map_data);
  void fuse_with_neighbours(Map& map, KeyFrame& keyframe) AIE_REQUIRES(map_data);
  void local_bundle_adjustment(Map& map, KeyFrame& keyframe) AIE_EXCLUDES(map_data);
  void cull_keyframes(Map& map, KeyFrame& keyframe) AIE_REQUIRES(map_data);

  Config config_;
  Atlas& atlas_;
  StepTimes& times_;
  KeyFrameDatabase* database_;
  const aie::place::Vocabulary* vocabulary_;
  bool threaded_;
  // Taken under the map mutex (tracking inserts and asks how busy local
  // mapping is while it holds the map), never the other way round.
  mutable Mutex queue_mutex_;
  std::condition_variable_any queue_cv_;
  std::condition_variable_any idle_cv_;  // signalled when a job ends with the queue empty
  std::condition_variable_any pause_cv_;  // signalled when the thread pauses or ends
  bool pause_requested_ AIE_GUARDED_BY(queue_mutex_) = false;
  bool paused_ AIE_GUARDED_BY(queue_mutex_) = false;
  KeyframeListener listener_;
  std::deque<Job> queue_ AIE_GUARDED_BY(queue_mutex_);
  bool stop_requested_ AIE_GUARDED_BY(queue_mutex_) = false;
  bool thread_running_ AIE_GUARDED_BY(queue_mutex_) = false;  // wait_until_idle() must not outlive the thread
  std::atomic<bool> busy_{false};
  std::atomic<bool> abort_ba_{false};
  std::atomic<int> ba_aborted_{0};
  std::atomic<int> processed_{0};
  std::thread thread_;
  std::shared_ptr<Map> recent_map_;                   // the map recent_points_ belong to
  std::list<std::shared_ptr<MapPoint>> recent_points_;  // created lately, still on probation
  uint64_t ba_mark_ = 0;
};

}  // namespace aie::slam
