#include "aie/slam/feature/sim3_search.hpp"

#include <limits>
#include <unordered_set>

#include "aie/slam/data/keyframe.hpp"
#include "aie/slam/feature/orb_matcher.hpp"

namespace aie::slam {

namespace {

// The keypoint of `kf` that best matches `point` seen at p_cam (kf's camera
// frame, in the scale of the point's own map), or -1.
int best_keypoint(const KeyFrame& kf, const MapPoint& point, const Eigen::Vector3d& p_cam, double radius_px,
                  int max_distance, const std::vector<bool>* taken) AIE_REQUIRES(map_data) {
  if (p_cam.z() <= 0) return -1;
  const CameraGeometry& cam = *kf.camera;
  const Eigen::Vector2d px = cam.project(p_cam);
  if (!cam.in_image(px)) return -1;
  const double dist = p_cam.norm();
  if (dist < 0.8 * point.min_distance || dist > 1.2 * point.max_distance) return -1;
  const ScalePyramid& pyr = *kf.pyramid;
  const Features& f = *kf.features;
  const int level = point.predict_level(dist, pyr);
  const double r = radius_px * pyr.scale[level];
  int best = std::numeric_limits<int>::max(), best_i = -1;
  for (int c : f.grid.query(px.x(), px.y(), r, std::max(0, level - 1), level + 1, f.undistorted, f.keypoints)) {
    if (taken && (*taken)[c]) continue;
    const int d = descriptor_distance(point.descriptor, f.descriptors.row(c));
    if (d < best) {
      best = d;
      best_i = c;
    }
  }
  return best <= max_distance ? best_i : -1;
}

}  // namespace

int search_by_bow(const KeyFrame& kf1, const aie::place::FeatureVector& direct1, const KeyFrame& kf2,
                  const aie::place::FeatureVector& direct2, std::vector<std::shared_ptr<MapPoint>>& matches12,
                  double ratio) {
  matches12.assign(kf1.map_points.size(), nullptr);
  if (!kf1.features || !kf2.features) return 0;
  const Features& f1 = *kf1.features;
  const Features& f2 = *kf2.features;
  std::vector<int> source(f2.size(), -1), source_distance(f2.size(), std::numeric_limits<int>::max());
  auto a = direct1.begin(), b = direct2.begin();
  while (a != direct1.end() && b != direct2.end()) {
    if (a->first != b->first) {
      if (a->first < b->first)
        ++a;
      else
        ++b;
      continue;
    }
    for (unsigned int i1 : a->second) {
      if (i1 >= kf1.map_points.size() || !kf1.map_points[i1] || kf1.map_points[i1]->bad) continue;
      int best = std::numeric_limits<int>::max(), second = best, best_i2 = -1;
      for (unsigned int i2 : b->second) {
        if (i2 >= kf2.map_points.size() || !kf2.map_points[i2] || kf2.map_points[i2]->bad) continue;
        const int d = descriptor_distance(f1.descriptors.row(static_cast<int>(i1)), f2.descriptors.row(static_cast<int>(i2)));
        if (d < best) {
          second = best;
          best = d;
          best_i2 = static_cast<int>(i2);
        } else if (d < second) {
          second = d;
        }
      }
      if (best_i2 < 0 || best > kMatchThresholdLow || best >= ratio * second) continue;
      if (best < source_distance[best_i2]) {
        source[best_i2] = static_cast<int>(i1);
        source_distance[best_i2] = best;
      }
    }
    ++a;
    ++b;
  }
  // The 30-bin rotation check, as every other matcher does.
  std::vector<float> diffs(f2.size(), -1.0f);
  for (size_t i2 = 0; i2 < f2.size(); ++i2)
    if (source[i2] >= 0) {
      float d = f1.keypoints[source[i2]].angle - f2.keypoints[i2].angle;
      if (d < 0) d += 360.0f;
      diffs[i2] = d;
    }
  for (int i2 : rotation_consistency_outliers(diffs)) source[i2] = -1;
  int n = 0;
  for (size_t i2 = 0; i2 < f2.size(); ++i2) {
    if (source[i2] < 0) continue;
    matches12[source[i2]] = kf2.map_points[i2];
    ++n;
  }
  return n;
}

int search_by_sim3(const KeyFrame& kf1, const KeyFrame& kf2, std::vector<std::shared_ptr<MapPoint>>& matches12,
                   const Sim3& S12, double radius_px) {
  if (!kf1.features || !kf2.features) return 0;
  const Sim3 S21 = S12.inverse();
  const size_t n1 = kf1.map_points.size(), n2 = kf2.map_points.size();
  std::vector<bool> matched1(n1, false), matched2(n2, false);
  std::unordered_set<const MapPoint*> already2;
  for (size_t i1 = 0; i1 < n1 && i1 < matches12.size(); ++i1)
    if (matches12[i1]) {
      matched1[i1] = true;
      already2.insert(matches12[i1].get());
    }
  for (size_t i2 = 0; i2 < n2; ++i2)
    if (kf2.map_points[i2] && already2.count(kf2.map_points[i2].get())) matched2[i2] = true;
  // kf1's points into kf2, and kf2's into kf1.
  std::vector<int> match1(n1, -1), match2(n2, -1);
  for (size_t i1 = 0; i1 < n1; ++i1) {
    const auto& mp = kf1.map_points[i1];
    if (!mp || mp->bad || matched1[i1]) continue;
    match1[i1] = best_keypoint(kf2, *mp, S21 * (kf1.T_cw * mp->position), radius_px, kMatchThresholdHigh, nullptr);
  }
  for (size_t i2 = 0; i2 < n2; ++i2) {
    const auto& mp = kf2.map_points[i2];
    if (!mp || mp->bad || matched2[i2]) continue;
    match2[i2] = best_keypoint(kf1, *mp, S12 * (kf2.T_cw * mp->position), radius_px, kMatchThresholdHigh, nullptr);
  }
  int added = 0;
  if (matches12.size() < n1) matches12.resize(n1);
  for (size_t i1 = 0; i1 < n1; ++i1) {
    const int i2 = match1[i1];
    if (i2 < 0 || match2[i2] != static_cast<int>(i1)) continue;
    const auto& mp2 = kf2.map_points[i2];
    if (!mp2 || mp2->bad) continue;
    matches12[i1] = mp2;
    ++added;
  }
  return added;
}

int search_by_projection_sim3(const KeyFrame& kf, const Sim3& S_cw, const std::vector<std::shared_ptr<MapPoint>>& points,
                              std::vector<std::shared_ptr<MapPoint>>& matches, double radius_px) {
  if (!kf.features) return 0;
  matches.resize(kf.map_points.size());
  std::unordered_set<const MapPoint*> already;
  std::vector<bool> taken(matches.size(), false);
  for (size_t i = 0; i < matches.size(); ++i)
    if (matches[i]) {
      already.insert(matches[i].get());
      taken[i] = true;
    }
  // The rigid pose projects as the similarity does, and its camera centre is
  // in the world's scale, as the points' distance ranges are.
  const Eigen::Isometry3d T_cw = S_cw.rigid();
  const Eigen::Vector3d center = T_cw.inverse().translation();
  int added = 0;
  for (const auto& mp : points) {
    if (!mp || mp->bad || already.count(mp.get())) continue;
    const Eigen::Vector3d ray = mp->position - center;
    const double dist = ray.norm();
    if (!(dist > 0) || ray.dot(mp->normal) < 0.5 * dist) continue;
    const int i = best_keypoint(kf, *mp, T_cw * mp->position, radius_px, kMatchThresholdLow, &taken);
    if (i < 0) continue;
    matches[i] = mp;
    taken[i] = true;
    already.insert(mp.get());
    ++added;
  }
  return added;
}

}  // namespace aie::slam
