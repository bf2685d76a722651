// Descriptor matching: window search for initialisation, projection searches
// for tracking, epipolar search for triangulation and map point fusion.
// Callers hold the map mutex for every function that touches map points
// (AIE_REQUIRES(map_data)).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "aie/place/vocabulary.hpp"
#include "aie/slam/data/map_lock.hpp"

namespace aie::slam {

struct Frame;
class KeyFrame;
class MapPoint;
class Map;

int descriptor_distance(const cv::Mat& a, const cv::Mat& b);  // Hamming, 256 bits

constexpr int kMatchThresholdLow = 50;
constexpr int kMatchThresholdHigh = 100;

// Keypoints of f1 on levels 0..max_level matched to f2 within `window` px of
// their previous matched position (prev_matched, updated); level 0 (ORB-SLAM's
// rule) to level 0 only, otherwise to a level within one. Returns
// matches12[i1] = i2 or -1.
int search_for_initialization(const Frame& f1, const Frame& f2, std::vector<Eigen::Vector2d>& prev_matched,
                              std::vector<int>& matches12, double window, double ratio = 0.9, bool check_orientation = true,
                              int max_level = 0);

// Projects the last frame's inlier points with current.T_cw and matches them.
int search_by_projection(Frame& current, const Frame& last, double radius_px, bool check_orientation = true)
    AIE_REQUIRES(map_data);

// Tracking's projection search of the last frame: ORB-SLAM's motion-model
// search window, and the least it must match.
constexpr double kProjectionRadiusPx = 15.0;
constexpr int kMinProjectionMatches = 20;

// The last frame's points projected with frame.T_cw and matched within
// kProjectionRadiusPx of where they land, or twice that when that finds under
// kMinProjectionMatches. Clears frame's earlier matches. Returns the matches.
int match_last_frame(Frame& frame, const Frame& last) AIE_REQUIRES(map_data);

// Projects local map points (not yet matched in `current`) into it. Points
// predicted in view get visible++ by the caller. radius scaled by the level.
int search_by_projection(Frame& current, const std::vector<std::shared_ptr<MapPoint>>& points, double radius_px,
                         double ratio = 0.8) AIE_REQUIRES(map_data);

// Brute-force descriptor matching of a keyframe's points against a frame, with
// a ratio test and orientation check (stands in for bag-of-words matching).
int search_by_descriptor(const KeyFrame& keyframe, Frame& frame, double ratio = 0.7) AIE_REQUIRES(map_data);

// Bag-of-words matching for relocalisation (ORB-SLAM's SearchByBoW): a
// keyframe's points against the frame's features under the same vocabulary
// node (the direct indexes, kWordsLevelsUp), Hamming <= kMatchThresholdLow,
// ratio test and orientation check. Fills frame.map_points (cleared first).
int search_by_bow(const KeyFrame& keyframe, const aie::place::FeatureVector& keyframe_direct, Frame& frame,
                  double ratio = 0.75) AIE_REQUIRES(map_data);

// The keyframe's points that the frame has not matched yet, projected with
// frame.T_cw and matched to its free keypoints within radius_px (scaled by
// the predicted level) at Hamming <= max_distance, with the orientation
// check: relocalisation's guided search. Returns the matches added.
int search_by_projection(Frame& frame, const KeyFrame& keyframe, double radius_px, int max_distance)
    AIE_REQUIRES(map_data);

// Unmatched features of kf1 and kf2 consistent with the fundamental matrix
// F12 (x1^T F12 x2 = 0). Returns pairs (i1, i2).
std::vector<std::pair<int, int>> search_for_triangulation(const KeyFrame& kf1, const KeyFrame& kf2,
                                                          const Eigen::Matrix3d& F12, bool check_orientation = true)
    AIE_REQUIRES(map_data);

// Projects points into kf: merges with the point already there or adds an
// observation. Returns the number fused. `unmatched_in_view`, when given,
// collects the points that kf views (in the image, within their scale range
// and viewing angle) but that matched none of its features.
int fuse(Map& map, KeyFrame& kf, const std::vector<std::shared_ptr<MapPoint>>& points, double radius_px = 3.0,
         std::vector<MapPoint*>* unmatched_in_view = nullptr) AIE_REQUIRES(map_data);

// Keeps the matches in the three most populated rotation bins (30 bins).
// angle_diffs[i] < 0 marks an absent match; returns the indices to drop.
std::vector<int> rotation_consistency_outliers(const std::vector<float>& angle_diffs);

}  // namespace aie::slam
