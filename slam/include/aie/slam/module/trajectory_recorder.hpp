// Tracking's account of every frame: one record per frame, expressed through
// its reference keyframe so that the trajectory follows the final map, and the
// tracking-side Stats (frame counts, tracked time, initialisation figures).
// Tracking writes; System reads from any thread.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "aie/slam/system.hpp"
#include "aie/slam/thread_annotations.hpp"
#include "aie/slam/types.hpp"

namespace aie::slam {

class Map;
class KeyFrame;

class TrajectoryRecorder {
 public:
  struct FrameRecord {
    double timestamp = 0;
    bool tracked = false;
    std::shared_ptr<Map> map;
    std::shared_ptr<KeyFrame> reference;
    Eigen::Isometry3d T_c_ref = Eigen::Isometry3d::Identity();
  };

  // Each returns the new record's index.
  size_t add_untracked(double timestamp);
  size_t add_tracked(double timestamp, std::shared_ptr<Map> map, std::shared_ptr<KeyFrame> reference,
                     const Eigen::Isometry3d& T_c_ref);
  // An untracked record gets its pose later: the initialiser's reference frame
  // once it is the first keyframe, or a frame posed once the map existed
  // (`posed_after_init`, Config::pose_frames_before_init).
  void set_tracked(size_t record, std::shared_ptr<Map> map, std::shared_ptr<KeyFrame> reference,
                   const Eigen::Isometry3d& T_c_ref, bool posed_after_init);

  // Map `from` was merged into `into`: its records are `into`'s, their
  // poses relative to their reference keyframe rescaled by `scale` (the
  // keyframes moved by a similarity). Returns those records' references.
  std::vector<std::shared_ptr<KeyFrame>> reassign_map(const std::shared_ptr<Map>& from,
                                                      const std::shared_ptr<Map>& into, double scale);

  // Counts the frame at `timestamp` once it has its state (`before`: the
  // state before the frame); time in state Ok adds up from frame to frame.
  void count_frame(double timestamp, TrackingState before, TrackingState after, int maps);
  void count_init_failure(InitFailure reason);
  void count_relocalisation_attempt();
  void count_relocalisation(const Relocalisation& relocalisation);
  void count_collapse(const MapCollapse& collapse);
  void count_all_level_attempt();
  // The first initialisation only: the data time since the first record, and
  // the least parallax it needed.
  void count_initialisation(double timestamp, double min_parallax_deg);

  // Copies (the records point into the maps; callers lock those).
  std::vector<FrameRecord> records() const;
  Stats stats() const;

 private:
  mutable Mutex mutex_;
  std::vector<FrameRecord> records_ AIE_GUARDED_BY(mutex_);
  Stats stats_ AIE_GUARDED_BY(mutex_);
  std::optional<double> last_counted_timestamp_ AIE_GUARDED_BY(mutex_);
};

}  // namespace aie::slam
