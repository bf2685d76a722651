// Guided matching between two keyframes related by a Sim(3) (loop closing,
// and map merging after it): the matches that bag-of-words found leave the
// points whose words differ, which projection through the similarity finds.
// Callers hold the map mutex (both keyframes' maps, when they differ).
#pragma once

#include <memory>
#include <vector>

#include "aie/place/vocabulary.hpp"
#include "aie/slam/data/map_lock.hpp"
#include "aie/slam/geometry/sim3.hpp"

namespace aie::slam {

class KeyFrame;
class MapPoint;

// Bag-of-words matching of two keyframes' points (ORB-SLAM's SearchByBoW
// between keyframes): under the same vocabulary node of their direct
// indexes, each of kf1's points to the nearest of kf2's, Hamming <=
// kMatchThresholdLow, ratio test, one kf1 point per kf2 point, then the
// rotation check. Fills matches12 (sized to kf1's keypoints); returns the count.
int search_by_bow(const KeyFrame& kf1, const aie::place::FeatureVector& direct1, const KeyFrame& kf2,
                  const aie::place::FeatureVector& direct2, std::vector<std::shared_ptr<MapPoint>>& matches12,
                  double ratio = 0.75) AIE_REQUIRES(map_data);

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
