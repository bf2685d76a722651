// Loop correction (ORB-SLAM's CorrectLoop): the loop's Sim(3) moves the
// current keyframe and its covisible neighbours and their points into the
// loop keyframe's frame; the duplicated points are fused; the new
// covisibility links are the loop's edges; then the essential graph
// (spanning tree, covisibility edges of weight >= kEssentialMinWeight, loop
// edges) is optimised over Sim(3) and every point follows the keyframe it
// was corrected by (or its reference keyframe).
#pragma once

#include <cstdint>
#include <set>
#include <utility>

#include "aie/slam/data/map_lock.hpp"
#include "aie/slam/module/loop_detector.hpp"

namespace aie::slam {

class Map;
class KeyFrame;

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

// Caller holds the map's mutex, and nothing else changes the map meanwhile
// (local mapping stopped between keyframes). Adds the loop's edges to `edges`.
LoopCorrection correct_loop(Map& map, KeyFrame& current, const LoopMatch& loop, LoopEdges& edges)
    AIE_REQUIRES(map_data);

}  // namespace aie::slam
