// Guided matching between two keyframes related by a Sim(3) (loop closing,
// and map merging after it): the matches that bag-of-words found leave the
// points whose words differ, which projection through the similarity finds.
// Callers hold the map mutex (both keyframes' maps, when they differ).
#pragma once

#include <memory>
#include <vector>

#include "aie/slam/data/map_lock.hpp"
#include "aie/slam/geometry/sim3.hpp"

namespace aie::slam {

class KeyFrame;
class MapPoint;

// matches12[i1]: kf2's point matched to kf1's keypoint i1 (null: none).
// kf1's unmatched points are projected into kf2 with S21 and kf2's into kf1
// with S12, each within radius_px scaled by the predicted level, Hamming <=
// kMatchThresholdHigh; a pair found both ways is added. Returns the number added.
int search_by_sim3(const KeyFrame& kf1, const KeyFrame& kf2, std::vector<std::shared_ptr<MapPoint>>& matches12,
                   const Sim3& S12, double radius_px) AIE_REQUIRES(map_data);

// `points` projected into kf with the world->camera similarity S_cw and
// matched to its keypoints that `matches` leaves free (matches[i]: the point
// given to keypoint i), within radius_px scaled by the predicted level,
// Hamming <= kMatchThresholdLow. Returns the number added.
int search_by_projection_sim3(const KeyFrame& kf, const Sim3& S_cw, const std::vector<std::shared_ptr<MapPoint>>& points,
                              std::vector<std::shared_ptr<MapPoint>>& matches, double radius_px) AIE_REQUIRES(map_data);

}  // namespace aie::slam
