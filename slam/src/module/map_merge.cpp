#include "aie/slam/module/map_merge.hpp"

#include <algorithm>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "aie/slam/data/map.hpp"
#include "aie/slam/feature/orb_matcher.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"

namespace aie::slam {

namespace {

// The fusion window for the other map's points at the seam (px at level 0), as loop fusion's.
constexpr double kMergeFuseRadiusPx = 4.0;
// The welding BA's passes (Huber, then without), as the final BA's first pass and local BA's.
constexpr int kWeldingFirstIterations = 5;
constexpr int kWeldingSecondIterations = 10;
// The welding BA's marks, apart from local mapping's (which start at 2^40).
constexpr uint64_t kWeldingMark = uint64_t{3} << 40;

// Re-roots the spanning tree that holds `root` at it: the links on its path
// to the old root are reversed, so that it can hang from the other map.
void reroot(KeyFrame& root) AIE_REQUIRES(map_data) {
  std::vector<KeyFrame*> path = {&root};
  while (path.back()->parent) path.push_back(path.back()->parent.get());
  for (size_t k = path.size() - 1; k > 0; --k) {
    KeyFrame* up = path[k];
    KeyFrame* down = path[k - 1];
    up->children.erase(down->id);
    down->parent.reset();
    up->parent = down->shared_from_this();
    down->children[up->id] = up;
  }
}

}  // namespace

void rescale_culled_chain(const std::vector<std::shared_ptr<KeyFrame>>& references, double scale) {
  std::unordered_set<const KeyFrame*> done;
  for (const auto& ref : references)
    for (KeyFrame* kf = ref.get(); kf && kf->bad && done.insert(kf).second; kf = kf->parent.get())
      kf->T_c_parent_at_cull.translation() *= scale;
}

MapMergeResult merge_maps(Map& active, Map& other, KeyFrame& current, const LoopMatch& match, LoopEdges& edges) {
  MapMergeResult result;
  KeyFrame& merge_kf = *match.loop_keyframe;
  if (current.bad || merge_kf.bad || &active == &other) return result;
  ++active.corrections;
  // 1. The similarity that takes the other map's world into the active one's:
  // a point p there is at match.S_cw * p in the current camera, which is at
  // current.T_cw in the active world.
  const Sim3 S_ao = Sim3(current.T_cw).inverse() * match.S_cw;
  const Sim3 S_oa = S_ao.inverse();
  result.scale = S_ao.s;
  std::unordered_set<uint64_t> other_ids;
  for (const auto& [id, kf] : other.keyframes()) {
    if (kf->bad) continue;
    other_ids.insert(id);
    kf->T_cw = (Sim3(kf->T_cw) * S_oa).rigid();
    ++result.keyframes_moved;
  }
  for (const auto& [id, mp] : other.points()) {
    if (mp->bad) continue;
    mp->position = S_ao * mp->position;
    mp->update_normal_and_depth();
    ++result.points_moved;
  }
  active.take_all(other);
  // 2. The spanning tree: the other map's tree hangs from the current keyframe
  // through the matched one (ORB-SLAM3's ChangeParent after inverting the path).
  reroot(merge_kf);
  merge_kf.parent = current.shared_from_this();
  current.children[merge_kf.id] = &merge_kf;
  // 3. Duplicates fused at the seam: the matched points, then the points
  // around the matched keyframe projected into the current keyframe and its
  // neighbours (now all in one frame, their own poses project them).
  std::vector<KeyFrame*> seam = current.best_covisibles(kWeldingWindow);
  seam.insert(seam.begin(), &current);
  std::vector<KeyFrame*> other_side = merge_kf.best_covisibles(kWeldingWindow);
  other_side.insert(other_side.begin(), &merge_kf);
  result.points_fused = take_matched_points(active, current, match);
  for (KeyFrame* kf : seam)
    if (!kf->bad) result.points_fused += fuse(active, *kf, match.loop_points, kMergeFuseRadiusPx);
  // And the other way, as ORB-SLAM3 does: the seam's points into the other
  // side's keyframes, for what the current keyframe did not see.
  std::vector<std::shared_ptr<MapPoint>> seam_points;
  {
    std::unordered_set<const MapPoint*> seen;
    for (KeyFrame* kf : seam)
      for (const auto& mp : kf->map_points)
        if (mp && !mp->bad && seen.insert(mp.get()).second) seam_points.push_back(mp);
  }
  for (KeyFrame* kf : other_side)
    if (!kf->bad) result.points_fused += fuse(active, *kf, seam_points, kMergeFuseRadiusPx);
  for (const auto* side : {&seam, &other_side})
    for (KeyFrame* kf : *side)
      if (!kf->bad) kf->update_connections();
  // The links across the seam are the merge's edges in the essential graph.
  std::map<uint64_t, std::set<uint64_t>> new_links;
  for (KeyFrame* kf : seam) {
    if (kf->bad) continue;
    for (const auto& [nid, entry] : kf->covisibility)
      if (other_ids.count(nid)) new_links[kf->id].insert(nid);
  }
  new_links[current.id].insert(merge_kf.id);
  // 4. The welding BA: both sides of the seam optimised, the keyframes beyond
  // that see their points fixed.
  std::vector<KeyFrame*> welded;
  std::unordered_set<uint64_t> welded_ids;
  for (const auto* side : {&seam, &other_side})
    for (KeyFrame* kf : *side)
      if (!kf->bad && welded_ids.insert(kf->id).second) welded.push_back(kf);
  std::unordered_map<uint64_t, Sim3> before;
  for (KeyFrame* kf : welded) before[kf->id] = Sim3(kf->T_cw);
  {
    BundleAdjuster ba;
    ba.collect_keyframes(active, welded, kWeldingMark + current.id);
    ba.solve(kWeldingFirstIterations, kWeldingSecondIterations);
    ba.apply(active);
  }
  result.welded_keyframes = static_cast<int>(welded.size());
  // 5. The essential graph of the merged map, the welded keyframes held: the
  // rest of each map follows what the welding moved at its edge.
  welded_ids.clear();
  for (KeyFrame* kf : welded)
    if (!kf->bad) welded_ids.insert(kf->id);
  if (!current.bad && !merge_kf.bad)
    result.pose_graph_converged =
        optimize_essential_graph(active, welded_ids, merge_kf, current, before, {}, new_links, edges, {});
  edges.insert(edge_key(current.id, merge_kf.id));
  return result;
}

}  // namespace aie::slam
