#include "aie/slam/module/loop_closing.hpp"

#include "aie/slam/data/map.hpp"
#include "aie/slam/log.hpp"
#include "aie/slam/module/local_mapping.hpp"

namespace aie::slam {

namespace {

LoopDetectorParams detector_params(const Config& config) {
  LoopDetectorParams p;
  p.seed = config.seed;
  return p;
}

}  // namespace

LoopClosing::LoopClosing(const Config& config, StepTimes& times, const KeyFrameDatabase& database,
                         LocalMapping& local_mapping)
    : config_(config),
      times_(times),
      local_mapping_(local_mapping),
      detector_(database, detector_params(config), times),
      threaded_(config.threaded && !config.deterministic) {}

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
}

std::vector<LoopClosure> LoopClosing::loops() const {
  MutexLock lock(loops_mutex_);
  return loops_;
}

void LoopClosing::process(const Job& job) {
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
  MutexLock lock(loops_mutex_);
  loops_.push_back(closure);
}

}  // namespace aie::slam
