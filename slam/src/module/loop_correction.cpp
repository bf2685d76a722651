#include "aie/slam/module/loop_correction.hpp"

#include <deque>
#include <map>
#include <unordered_map>
#include <unordered_set>

#include "aie/slam/data/map.hpp"
#include "aie/slam/feature/orb_matcher.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"
#include "aie/slam/optimize/pose_graph.hpp"

namespace aie::slam {

std::pair<uint64_t, uint64_t> edge_key(uint64_t a, uint64_t b) { return a < b ? std::make_pair(a, b) : std::make_pair(b, a); }

namespace {

// ORB-SLAM's fusion window for the loop's points (px at level 0).
constexpr double kLoopFuseRadiusPx = 4.0;

}  // namespace

int take_matched_points(Map& map, KeyFrame& current, const LoopMatch& loop) {
  int n = 0;
  for (size_t i = 0; i < loop.matches.size() && i < current.map_points.size(); ++i) {
    const std::shared_ptr<MapPoint>& loop_point = loop.matches[i];
    if (!loop_point || loop_point->bad) continue;
    const std::shared_ptr<MapPoint> own = current.map_points[i];
    if (own == loop_point) continue;
    if (own && !own->bad) {
      map.replace_point(own.get(), loop_point);
    } else if (!loop_point->observations.count(current.id)) {
      current.map_points[i] = loop_point;
      loop_point->add_observation(&current, static_cast<int>(i));
      loop_point->compute_distinctive_descriptor();
    } else {
      continue;
    }
    ++n;
  }
  return n;
}

bool optimize_essential_graph(Map& map, const std::unordered_set<uint64_t>& fixed, const KeyFrame& loop_keyframe,
                              const KeyFrame& current, const std::unordered_map<uint64_t, Sim3>& before,
                              const std::unordered_map<uint64_t, Sim3>& corrected,
                              const std::map<uint64_t, std::set<uint64_t>>& new_links, const LoopEdges& loop_edges,
                              const std::unordered_map<MapPoint*, uint64_t>& corrected_by) {
  PoseGraph graph;
  std::unordered_map<uint64_t, int> vertex;
  std::vector<KeyFrame*> keyframes;
  std::vector<Sim3> measured_from;  // per vertex: the pose the old edges were measured at
  for (const auto& [id, kf] : map.keyframes()) {
    if (kf->bad) continue;
    vertex[id] = static_cast<int>(keyframes.size());
    keyframes.push_back(kf.get());
    auto c = corrected.find(id);
    PoseGraph::Vertex v;
    v.S_cw = c != corrected.end() ? c->second : Sim3(kf->T_cw);
    v.fixed = fixed.count(id) > 0;
    graph.vertices.push_back(v);
    auto b = before.find(id);
    measured_from.push_back(b != before.end() ? b->second : Sim3(kf->T_cw));
  }
  if (!vertex.count(loop_keyframe.id)) return false;
  std::set<std::pair<uint64_t, uint64_t>> inserted;
  auto add_edge = [&](uint64_t a, uint64_t b, bool after_correction) {
    auto ia = vertex.find(a), ib = vertex.find(b);
    if (a == b || ia == vertex.end() || ib == vertex.end()) return;
    if (!inserted.insert(edge_key(a, b)).second) return;
    const Sim3& Sa = after_correction ? graph.vertices[ia->second].S_cw : measured_from[ia->second];
    const Sim3& Sb = after_correction ? graph.vertices[ib->second].S_cw : measured_from[ib->second];
    graph.edges.push_back({ia->second, ib->second, Sb * Sa.inverse()});
  };
  // The loop's new links, strong ones only (the current-loop pair always).
  for (const auto& [id, links] : new_links) {
    auto iv = vertex.find(id);
    if (iv == vertex.end()) continue;
    KeyFrame* kf = keyframes[iv->second];
    for (uint64_t other : links) {
      const bool the_loop = (id == current.id && other == loop_keyframe.id) || (other == current.id && id == loop_keyframe.id);
      auto w = kf->covisibility.find(other);
      if (!the_loop && (w == kf->covisibility.end() || w->second.second < kEssentialMinWeight)) continue;
      add_edge(id, other, true);
    }
  }
  add_edge(current.id, loop_keyframe.id, true);
  for (KeyFrame* kf : keyframes) {
    if (kf->parent && !kf->parent->bad) add_edge(kf->id, kf->parent->id, false);
    for (const auto& [nid, entry] : kf->covisibility)
      if (nid < kf->id && entry.second >= kEssentialMinWeight) add_edge(kf->id, nid, false);
  }
  for (const auto& [a, b] : loop_edges) add_edge(a, b, false);
  std::vector<Sim3> initial;
  for (const auto& v : graph.vertices) initial.push_back(v.S_cw);
  const bool ok = optimize_pose_graph(graph, 20);
  if (!ok) return false;
  for (size_t k = 0; k < keyframes.size(); ++k) keyframes[k]->T_cw = graph.vertices[k].S_cw.rigid();
  // Each point moves with the keyframe it was corrected by, or its reference.
  for (const auto& [pid, mp] : map.points()) {
    if (mp->bad) continue;
    int v = -1;
    auto cb = corrected_by.find(mp.get());
    if (cb != corrected_by.end() && vertex.count(cb->second)) v = vertex[cb->second];
    if (v < 0 && mp->reference_keyframe && vertex.count(mp->reference_keyframe->id))
      v = vertex[mp->reference_keyframe->id];
    for (auto it = mp->observations.begin(); v < 0 && it != mp->observations.end(); ++it)
      if (vertex.count(it->first)) v = vertex[it->first];
    if (v < 0) continue;
    mp->position = graph.vertices[v].S_cw.inverse() * (initial[v] * mp->position);
    mp->update_normal_and_depth();
  }
  return true;
}

LoopCorrection correct_loop(Map& map, KeyFrame& current, const LoopMatch& loop, LoopEdges& loop_edges) {
  LoopCorrection result;
  KeyFrame& loop_kf = *loop.loop_keyframe;
  if (current.bad || loop_kf.bad) return result;
  ++map.corrections;
  // 1. The loop's similarity, propagated to the current keyframe's neighbours
  // through their poses relative to it.
  std::vector<KeyFrame*> moved = current.best_covisibles(-1);
  moved.push_back(&current);
  const Eigen::Isometry3d T_wc = current.T_cw.inverse();
  std::unordered_map<uint64_t, Sim3> before, corrected;
  for (KeyFrame* kf : moved) {
    before[kf->id] = Sim3(kf->T_cw);
    corrected[kf->id] = kf == &current ? loop.S_cw : Sim3(kf->T_cw * T_wc) * loop.S_cw;
  }
  std::unordered_map<MapPoint*, uint64_t> corrected_by;
  for (KeyFrame* kf : moved) {
    const Sim3 S_wi = corrected[kf->id].inverse();
    const Sim3& S_iw = before[kf->id];
    for (const auto& mp : kf->map_points) {
      if (!mp || mp->bad || corrected_by.count(mp.get())) continue;
      mp->position = S_wi * (S_iw * mp->position);
      corrected_by[mp.get()] = kf->id;
    }
  }
  for (KeyFrame* kf : moved) kf->T_cw = corrected[kf->id].rigid();
  for (const auto& [mp, id] : corrected_by)
    if (!mp->bad) mp->update_normal_and_depth();
  result.keyframes_moved = static_cast<int>(moved.size());
  // 2. Duplicates fused: the matched points, then the loop's points projected
  // into every moved keyframe.
  result.points_fused = take_matched_points(map, current, loop);
  std::map<uint64_t, std::set<uint64_t>> previous;
  for (KeyFrame* kf : moved) {
    if (kf->bad) continue;
    result.points_fused += fuse(map, *kf, loop.loop_points, kLoopFuseRadiusPx);
    for (const auto& [nid, entry] : kf->covisibility) previous[kf->id].insert(nid);
  }
  // 3. The links that the fusion made are the loop's edges.
  std::unordered_set<uint64_t> moved_ids;
  for (KeyFrame* kf : moved) moved_ids.insert(kf->id);
  for (KeyFrame* kf : moved)
    if (!kf->bad) kf->update_connections();
  std::map<uint64_t, std::set<uint64_t>> new_links;
  for (KeyFrame* kf : moved) {
    if (kf->bad) continue;
    for (const auto& [nid, entry] : kf->covisibility)
      if (!previous[kf->id].count(nid) && !moved_ids.count(nid)) new_links[kf->id].insert(nid);
  }
  new_links[current.id].insert(loop_kf.id);
  for (const auto& [id, links] : new_links) result.new_loop_edges += static_cast<int>(links.size());
  // 4. The essential graph spreads the correction over the whole loop.
  result.pose_graph_converged =
      optimize_essential_graph(map, {loop_kf.id}, loop_kf, current, before, corrected, new_links, loop_edges, corrected_by);
  loop_edges.insert(edge_key(current.id, loop_kf.id));
  return result;
}

GlobalBaUpdate apply_global_ba(Map& map, BundleAdjuster& ba) {
  GlobalBaUpdate result;
  std::unordered_map<const KeyFrame*, Eigen::Isometry3d> before;
  for (const auto& [id, kf] : map.keyframes())
    if (!kf->bad) before[kf.get()] = kf->T_cw;
  ba.apply(map);
  ++map.corrections;
  // Down the spanning tree from the keyframes the BA held: a child keeps its
  // pose relative to its parent as it was just before the update.
  std::unordered_set<const KeyFrame*> corrected;
  std::deque<KeyFrame*> queue;
  for (const auto& [id, kf] : map.keyframes())
    if (!kf->bad && ba.holds(kf.get())) {
      corrected.insert(kf.get());
      queue.push_back(kf.get());
    }
  while (!queue.empty()) {
    KeyFrame* parent = queue.front();
    queue.pop_front();
    for (const auto& [cid, child] : parent->children) {
      if (child->bad || corrected.count(child)) continue;
      auto bc = before.find(child), bp = before.find(parent);
      if (bc == before.end() || bp == before.end()) continue;
      child->T_cw = bc->second * bp->second.inverse() * parent->T_cw;
      corrected.insert(child);
      queue.push_back(child);
      ++result.keyframes_propagated;
    }
  }
  // A point made meanwhile keeps its position in its reference keyframe.
  for (const auto& [pid, mp] : map.points()) {
    if (mp->bad || ba.holds(mp.get())) continue;
    const KeyFrame* ref = mp->reference_keyframe;
    if (!ref || !corrected.count(ref)) continue;
    auto b = before.find(ref);
    if (b == before.end()) continue;
    mp->position = ref->T_cw.inverse() * (b->second * mp->position);
    mp->update_normal_and_depth();
    ++result.points_propagated;
  }
  return result;
}

}  // namespace aie::slam
