// Loop correction (ORB-SLAM's CorrectLoop): the loop's Sim(3) moves the
// current keyframe and its covisible neighbours and their points into the
// loop keyframe's frame; the duplicated points are fused; the new
// covisibility links are the loop's edges; then the essential graph
// (spanning tree, covisibility edges of weight >= kEssentialMinWeight, loop
// edges) is optimised over Sim(3) and every point follows the keyframe it
// was corrected by (or its reference keyframe).
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "aie/slam/data/map_lock.hpp"
#include "aie/slam/module/loop_detector.hpp"

namespace aie::slam {

class Map;
class KeyFrame;
class MapPoint;
class BundleAdjuster;

// The loop edges of a map, as (smaller id, larger id), kept for every later
// essential graph of that map.
using LoopEdges = std::set<std::pair<uint64_t, uint64_t>>;

// Covisibility edges at least this strong join the essential graph (ORB-SLAM's 100).
constexpr int kEssentialMinWeight = 100;

struct LoopCorrection {
  int keyframes_moved = 0;  // the current keyframe and its neighbours
  int points_fused = 0;
  int new_loop_edges = 0;
  bool pose_graph_converged = false;
};

// An edge's key in LoopEdges.
std::pair<uint64_t, uint64_t> edge_key(uint64_t a, uint64_t b);

// The keypoints of `current` take the points they were matched to
// (`loop.matches`): a point of its own is replaced, a free keypoint observes
// it. Returns how many. Caller holds the map's mutex.
int take_matched_points(Map& map, KeyFrame& current, const LoopMatch& loop) AIE_REQUIRES(map_data);

// The essential graph of `map` (spanning tree, covisibility edges of weight
// >= kEssentialMinWeight, `loop_edges`, the new links and the
// current-loop pair) with its vertices at `corrected` where given (else the
// keyframe's pose), the keyframes in `fixed` held; its edges measured at
// `before` (else the keyframe's pose), except the new links, measured at the
// vertices' values. Optimises it and moves every keyframe, and every point
// with the keyframe it was corrected by (`corrected_by`, else its reference).
// Returns false when Ceres failed. Caller holds the map's mutex.
bool optimize_essential_graph(Map& map, const std::unordered_set<uint64_t>& fixed, const KeyFrame& loop_keyframe,
                              const KeyFrame& current, const std::unordered_map<uint64_t, Sim3>& before,
                              const std::unordered_map<uint64_t, Sim3>& corrected,
                              const std::map<uint64_t, std::set<uint64_t>>& new_links, const LoopEdges& loop_edges,
                              const std::unordered_map<MapPoint*, uint64_t>& corrected_by) AIE_REQUIRES(map_data);

// Caller holds the map's mutex, and nothing else changes the map meanwhile
// (local mapping stopped between keyframes). Adds the loop's edges to `edges`.
LoopCorrection correct_loop(Map& map, KeyFrame& current, const LoopMatch& loop, LoopEdges& edges)
    AIE_REQUIRES(map_data);

struct GlobalBaUpdate {
  int keyframes_propagated = 0;  // added after the BA's copy was taken
  int points_propagated = 0;
};

// The end of the global BA after a loop (ORB-SLAM's RunGlobalBundleAdjustment),
// solved from a copy of `map` taken while tracking and local mapping went on:
// writes the result back (BundleAdjuster::apply), then moves what was added
// meanwhile by the correction of what the BA held: each new keyframe by its
// spanning-tree parent's (down the tree), each new point by its reference
// keyframe's. Counts a correction of the map (Map::corrections). Caller holds
// the map's mutex with local mapping stopped between keyframes.
GlobalBaUpdate apply_global_ba(Map& map, BundleAdjuster& ba) AIE_REQUIRES(map_data);

}  // namespace aie::slam
