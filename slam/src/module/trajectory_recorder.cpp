#include "aie/slam/module/trajectory_recorder.hpp"

#include <stdexcept>

namespace aie::slam {

size_t TrajectoryRecorder::add_untracked(double timestamp) {
  FrameRecord r;
  r.timestamp = timestamp;
  MutexLock lock(mutex_);
  records_.push_back(r);
  return records_.size() - 1;
}

size_t TrajectoryRecorder::add_tracked(double timestamp, std::shared_ptr<Map> map, std::shared_ptr<KeyFrame> reference,
                                       const Eigen::Isometry3d& T_c_ref) {
  FrameRecord r;
  r.timestamp = timestamp;
  r.tracked = true;
  r.map = std::move(map);
  r.reference = std::move(reference);
  r.T_c_ref = T_c_ref;
  MutexLock lock(mutex_);
  records_.push_back(r);
  return records_.size() - 1;
}

void TrajectoryRecorder::set_tracked(size_t record, std::shared_ptr<Map> map, std::shared_ptr<KeyFrame> reference,
                                     const Eigen::Isometry3d& T_c_ref, bool posed_after_init) {
  MutexLock lock(mutex_);
  FrameRecord& r = records_.at(record);
  if (r.tracked) throw std::logic_error("TrajectoryRecorder::set_tracked: the record is tracked already");
  r.tracked = true;
  r.map = std::move(map);
  r.reference = std::move(reference);
  r.T_c_ref = T_c_ref;
  ++stats_.frames_tracked;
  --stats_.frames_not_initialized;
  if (posed_after_init) ++stats_.frames_posed_after_init;
}

std::vector<std::shared_ptr<KeyFrame>> TrajectoryRecorder::reassign_map(const std::shared_ptr<Map>& from,
                                                                        const std::shared_ptr<Map>& into,
                                                                        double scale) {
  std::vector<std::shared_ptr<KeyFrame>> references;
  MutexLock lock(mutex_);
  for (FrameRecord& r : records_) {
    if (!r.tracked || r.map != from) continue;
    r.map = into;
    r.T_c_ref.translation() *= scale;
    if (r.reference) references.push_back(r.reference);
  }
  return references;
}

void TrajectoryRecorder::count_frame(double timestamp, TrackingState before, TrackingState after, int maps) {
  MutexLock lock(mutex_);
  const double dt = last_counted_timestamp_ ? timestamp - *last_counted_timestamp_ : 0.0;
  last_counted_timestamp_ = timestamp;
  ++stats_.frames;
  if (after == TrackingState::Ok) {
    ++stats_.frames_tracked;
    if (before == TrackingState::Ok) stats_.tracking_duration_s += dt;
  } else if (after == TrackingState::Lost) {
    ++stats_.frames_lost;
  } else {
    ++stats_.frames_not_initialized;
  }
  stats_.maps = maps;
}

void TrajectoryRecorder::count_init_failure(InitFailure reason) {
  MutexLock lock(mutex_);
  ++stats_.init_failures[to_string(reason)];
}

void TrajectoryRecorder::count_relocalisation_attempt() {
  MutexLock lock(mutex_);
  ++stats_.relocalisation_attempts;
}

void TrajectoryRecorder::count_relocalisation(const Relocalisation& relocalisation) {
  MutexLock lock(mutex_);
  stats_.relocalisations.push_back(relocalisation);
}

void TrajectoryRecorder::count_collapse(const MapCollapse& collapse) {
  MutexLock lock(mutex_);
  stats_.collapses.push_back(collapse);
}

void TrajectoryRecorder::count_all_level_attempt() {
  MutexLock lock(mutex_);
  ++stats_.init_all_level_attempts;
}

void TrajectoryRecorder::count_initialisation(double timestamp, double min_parallax_deg) {
  MutexLock lock(mutex_);
  if (stats_.init_time_s >= 0 || records_.empty()) return;
  stats_.init_time_s = timestamp - records_.front().timestamp;
  stats_.init_min_parallax_deg = min_parallax_deg;
}

std::vector<TrajectoryRecorder::FrameRecord> TrajectoryRecorder::records() const {
  MutexLock lock(mutex_);
  return records_;
}

Stats TrajectoryRecorder::stats() const {
  MutexLock lock(mutex_);
  return stats_;
}

}  // namespace aie::slam
