// The frames that came while the map could not start yet (Config::
// pose_frames_before_init): kept, then posed against the new map's two
// keyframes once it exists, so that the trajectory starts with the data.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <memory>
#include <vector>

#include "aie/slam/config.hpp"
#include "aie/slam/data/frame.hpp"
#include "aie/slam/data/map_lock.hpp"

namespace aie::slam {

class KeyFrame;

// Frames tracked backwards from the map's first keyframe reach this far back
// in time at most: the frames kept for it cost memory (~0.3 MB each before
// initialisation), and the view there has moved on.
constexpr double kBackwardWindowS = 2.0;

class PreInitPoser {
 public:
  explicit PreInitPoser(const Config& config) : config_(config) {}

  // A frame matched to the initialiser's reference that did not start the map.
  // matches12: reference keypoint -> this frame's keypoint, -1 none.
  void add_matched(size_t record, const Frame& frame, const std::vector<int>& matches12);
  // The initialiser takes a new reference at `new_reference_time`: the old one
  // (with its record) and the frames matched to it are kept for the backward
  // walk, those over kBackwardWindowS before the new reference are dropped.
  void replace_reference(size_t old_reference_record, const Frame& old_reference, double new_reference_time);
  void clear() { waiting_.clear(); }
  size_t waiting() const { return waiting_.size(); }

  struct PosedFrame {
    size_t record = 0;
    Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
  };
  // Poses the waiting frames against the new map's two keyframes and forgets
  // them: those matched to the first keyframe through their matches, the
  // earlier ones by tracking backwards from it, frame by frame, until one
  // fails. `reference` is the first keyframe's frame, `second_time` the
  // second keyframe's time. Caller holds the map lock.
  std::vector<PosedFrame> pose(const Frame& reference, const KeyFrame& first, const KeyFrame& second,
                               double second_time) AIE_REQUIRES(map_data);

 private:
  struct WaitingFrame {
    size_t record = 0;
    Frame frame;
    // Empty for frames before the reference (earlier references and the frames matched to them).
    std::vector<int> matches12;
  };
  Config config_;
  std::vector<WaitingFrame> waiting_;
};

}  // namespace aie::slam
