#include "aie/slam/data/keyframe.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "aie/slam/feature/orb_matcher.hpp"

namespace aie::slam {

KeyFrame::KeyFrame(uint64_t id_in, uint64_t map_id_in, const Frame& frame)
    : id(id_in),
      map_id(map_id_in),
      frame_id(frame.id),
      timestamp(frame.timestamp),
      camera(frame.camera),
      pyramid(frame.pyramid),
      features(frame.features),
      T_cw(frame.T_cw),
      map_points(frame.size()) {
  for (size_t i = 0; i < frame.size(); ++i)
    if (frame.map_points[i] && !frame.outlier[i]) map_points[i] = frame.map_points[i];
}

Eigen::Isometry3d KeyFrame::pose_cw() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const KeyFrame* kf = this;
  // Culled keyframes hand their pose on to the parent (depth bounded by the tree).
  while (kf->bad && kf->parent) {
    T = T * kf->T_c_parent_at_cull;
    kf = kf->parent.get();
  }
  return T * kf->T_cw;
}

std::vector<KeyFrame*> KeyFrame::best_covisibles(int n) const {
  std::vector<std::pair<int, KeyFrame*>> sorted;
  sorted.reserve(covisibility.size());
  for (const auto& [nid, entry] : covisibility)
    if (!entry.first->bad) sorted.push_back({entry.second, entry.first});
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) {
    if (a.first != b.first) return a.first > b.first;
    return a.second->id < b.second->id;
  });
  std::vector<KeyFrame*> result;
  for (const auto& s : sorted) {
    if (n >= 0 && static_cast<int>(result.size()) >= n) break;
    result.push_back(s.second);
  }
  return result;
}

int KeyFrame::tracked_points(int min_observations) const {
  int n = 0;
  for (const auto& p : map_points)
    if (p && !p->bad && static_cast<int>(p->observations.size()) >= min_observations) ++n;
  return n;
}

double KeyFrame::median_depth() const {
  std::vector<double> depths;
  for (const auto& p : map_points)
    if (p && !p->bad) depths.push_back((T_cw * p->position).z());
  if (depths.empty()) return 0;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  return depths[depths.size() / 2];
}

void KeyFrame::update_connections() {
  std::map<uint64_t, std::pair<KeyFrame*, int>> counts;
  for (const auto& p : map_points) {
    if (!p || p->bad) continue;
    for (const auto& [kid, obs] : p->observations) {
      if (kid == id || obs.first->bad) continue;
      auto& c = counts[kid];
      c.first = obs.first;
      ++c.second;
    }
  }
  // Edges need 15 shared points; the strongest neighbour is kept regardless so
  // that the graph stays connected.
  constexpr int kMinWeight = 15;
  KeyFrame* best = nullptr;
  int best_weight = 0;
  for (const auto& [kid, c] : counts)
    if (c.second > best_weight) {
      best_weight = c.second;
      best = c.first;
    }
  for (const auto& [kid, entry] : covisibility) entry.first->covisibility.erase(id);
  covisibility.clear();
  for (const auto& [kid, c] : counts) {
    if (c.second < kMinWeight && c.first != best) continue;
    covisibility[kid] = c;
    c.first->covisibility[id] = {this, c.second};
  }
  if (!parent && best && best->id < id) {
    // The spanning tree grows towards older keyframes only, so it has no cycles.
    parent = best->shared_from_this();
    best->children[id] = this;
  }
}

void KeyFrame::erase_connection(uint64_t neighbour_id) { covisibility.erase(neighbour_id); }

int KeyFrame::point_index(const MapPoint* point) const {
  for (size_t i = 0; i < map_points.size(); ++i)
    if (map_points[i].get() == point) return static_cast<int>(i);
  return -1;
}

MapPoint::MapPoint(uint64_t id_in, uint64_t map_id_in, const Eigen::Vector3d& pos, KeyFrame* reference)
    : id(id_in), map_id(map_id_in), first_keyframe_id(reference ? reference->id : 0), position(pos), reference_keyframe(reference) {}

MapPoint::MapPoint(uint64_t id_in, uint64_t map_id_in, const Eigen::Vector3d& pos, KeyFrame* reference,
                   uint64_t first_keyframe_id_in)
    : id(id_in), map_id(map_id_in), first_keyframe_id(first_keyframe_id_in), position(pos), reference_keyframe(reference) {}

void MapPoint::add_observation(KeyFrame* keyframe, int index) { observations[keyframe->id] = {keyframe, index}; }

void MapPoint::update_normal_and_depth() {
  if (observations.empty() || !reference_keyframe) return;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& [kid, obs] : observations) {
    const Eigen::Vector3d d = position - obs.first->camera_center();
    const double n = d.norm();
    if (n > 0) sum += d / n;
  }
  const double sn = sum.norm();
  if (sn > 0) normal = sum / sn;
  auto it = observations.find(reference_keyframe->id);
  if (it == observations.end()) {
    reference_keyframe = observations.begin()->second.first;
    it = observations.begin();
  }
  const KeyFrame* ref = it->second.first;
  const double dist = (position - ref->camera_center()).norm();
  const int level = ref->features->keypoints[it->second.second].octave;
  const ScalePyramid& pyr = *ref->pyramid;
  max_distance = dist * pyr.scale[level];
  min_distance = max_distance / pyr.scale[pyr.levels - 1];
}

void MapPoint::compute_distinctive_descriptor() {
  std::vector<cv::Mat> descs;
  for (const auto& [kid, obs] : observations)
    if (!obs.first->bad) descs.push_back(obs.first->features->descriptors.row(obs.second));
  if (descs.empty()) return;
  // The descriptor with the least median distance to the others.
  const size_t n = descs.size();
  std::vector<std::vector<int>> dist(n, std::vector<int>(n, 0));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) dist[i][j] = dist[j][i] = descriptor_distance(descs[i], descs[j]);
  int best_median = std::numeric_limits<int>::max();
  size_t best = 0;
  for (size_t i = 0; i < n; ++i) {
    std::vector<int> d = dist[i];
    std::sort(d.begin(), d.end());
    const int median = d[(n - 1) / 2];
    if (median < best_median) {
      best_median = median;
      best = i;
    }
  }
  descriptor = descs[best].clone();
}

int MapPoint::predict_level(double distance, const ScalePyramid& pyramid) const {
  if (distance <= 0) return 0;
  const int level = static_cast<int>(std::ceil(std::log(max_distance / distance) / pyramid.log_scale_factor));
  return std::clamp(level, 0, pyramid.levels - 1);
}

}  // namespace aie::slam
