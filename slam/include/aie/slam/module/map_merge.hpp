// Map merging (ORB-SLAM3's MergeLocal, simplified to one step): a keyframe of
// the active map was recognised in another map of the atlas (LoopDetector in
// its merge mode), so the other map's keyframes and points are moved into the
// active map through the Sim(3) between the two, the duplicated points around
// the seam are fused, the other map's spanning tree is re-rooted at the
// matched keyframe and hung from the current one, a welding BA refines both
// sides of the seam, and the essential graph of the merged map spreads what
// the welding moved (docs/design/0021-map-merging.md).
#pragma once

#include <memory>
#include <vector>

#include "aie/slam/data/map_lock.hpp"
#include "aie/slam/module/loop_correction.hpp"
#include "aie/slam/module/loop_detector.hpp"

namespace aie::slam {

class Map;
class KeyFrame;

struct MapMergeResult {
  int keyframes_moved = 0;  // the other map's, now the active one's
  int points_moved = 0;
  int points_fused = 0;  // duplicates merged at the seam
  int welded_keyframes = 0;  // optimised by the welding BA
  double scale = 1;  // of the similarity other map -> active map
  bool pose_graph_converged = false;
};

// The welding BA's window on each side of the seam (keyframes around the
// current and around the matched keyframe).
constexpr int kWeldingWindow = 12;

// Moves `other` into `active`: `match.loop_keyframe` is in `other` and
// `match.S_cw` is `current`'s pose in `other`'s frame. The caller holds both
// maps' mutexes (MapPairLock) and nothing else changes either map meanwhile
// (local mapping stopped between keyframes). `edges` holds the loop edges of
// both maps, in which the seam's edge is added. `other` is left empty.
MapMergeResult merge_maps(Map& active, Map& other, KeyFrame& current, const LoopMatch& match, LoopEdges& edges)
    AIE_REQUIRES(map_data);

// The translations of poses expressed relative to a keyframe of the merged
// map (a frame's pose relative to its reference, a culled keyframe's
// relative to its parent) are in the old map's scale: multiplying them by
// the merge's scale keeps each frame where its keyframes went. Walks each
// reference's chain of culled keyframes once. Caller holds both maps' mutexes.
void rescale_culled_chain(const std::vector<std::shared_ptr<KeyFrame>>& references, double scale)
    AIE_REQUIRES(map_data);

}  // namespace aie::slam
