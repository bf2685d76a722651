#include "aie/slam/feature/orb_matcher.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <unordered_set>

#include "aie/slam/data/keyframe.hpp"
#include "aie/slam/data/map.hpp"

namespace aie::slam {

int descriptor_distance(const cv::Mat& a, const cv::Mat& b) {
  uint64_t x[4], y[4];
  std::memcpy(x, a.ptr<uchar>(), 32);
  std::memcpy(y, b.ptr<uchar>(), 32);
  int d = 0;
  for (int i = 0; i < 4; ++i) d += __builtin_popcountll(x[i] ^ y[i]);
  return d;
}

namespace {

int distance_rows(const uchar* a, const uchar* b) {
  uint64_t x[4], y[4];
  std::memcpy(x, a, 32);
  std::memcpy(y, b, 32);
  int d = 0;
  for (int i = 0; i < 4; ++i) d += __builtin_popcountll(x[i] ^ y[i]);
  return d;
}

float angle_difference(float a, float b) {
  float d = a - b;
  if (d < 0) d += 360.0f;
  return d;
}

// Radius widening for points seen obliquely (ORB-SLAM's rule).
double radius_by_viewing_cos(double view_cos) { return view_cos > 0.998 ? 2.5 : 4.0; }

}  // namespace

std::vector<int> rotation_consistency_outliers(const std::vector<float>& angle_diffs) {
  constexpr int kBins = 30;
  std::vector<std::vector<int>> bins(kBins);
  for (size_t i = 0; i < angle_diffs.size(); ++i) {
    if (angle_diffs[i] < 0) continue;
    int bin = static_cast<int>(std::lround(angle_diffs[i] * kBins / 360.0f));
    bins[bin % kBins].push_back(static_cast<int>(i));
  }
  int first = -1, second = -1, third = -1;
  for (int b = 0; b < kBins; ++b) {
    const size_t n = bins[b].size();
    if (first < 0 || n > bins[first].size()) {
      third = second;
      second = first;
      first = b;
    } else if (second < 0 || n > bins[second].size()) {
      third = second;
      second = b;
    } else if (third < 0 || n > bins[third].size()) {
      third = b;
    }
  }
  const double max_count = first >= 0 ? static_cast<double>(bins[first].size()) : 0.0;
  if (second >= 0 && bins[second].size() < 0.1 * max_count) second = third = -1;
  if (third >= 0 && bins[third].size() < 0.1 * max_count) third = -1;
  std::vector<int> drop;
  for (int b = 0; b < kBins; ++b) {
    if (b == first || b == second || b == third) continue;
    drop.insert(drop.end(), bins[b].begin(), bins[b].end());
  }
  std::sort(drop.begin(), drop.end());
  return drop;
}

namespace {

// Keyframe feature i goes to its nearest candidate in the frame if that match is close and
// unambiguous (ratio test), and the frame feature keeps only the closest keyframe feature offered.
void offer_best_match(const Features& kf, int i, const Features& fr, const std::vector<unsigned int>& candidates,
                      double ratio, std::vector<int>& best_for_frame, std::vector<int>& source) {
  const uchar* d1 = kf.descriptors.ptr<uchar>(i);
  int best = std::numeric_limits<int>::max(), second = best, best_j = -1;
  for (unsigned int j : candidates) {
    const int d = distance_rows(d1, fr.descriptors.ptr<uchar>(static_cast<int>(j)));
    if (d < best) {
      second = best;
      best = d;
      best_j = static_cast<int>(j);
    } else if (d < second) {
      second = d;
    }
  }
  if (best_j < 0 || best > kMatchThresholdLow || best >= ratio * second) return;
  if (best < best_for_frame[best_j]) {
    best_for_frame[best_j] = best;
    source[best_j] = i;
  }
}

// Drops matches whose orientation change disagrees with the dominant rotation, then gives the frame
// the keyframe's map points for the rest; returns how many it gave.
int assign_rotation_consistent(const KeyFrame& keyframe, Frame& frame, std::vector<int>& source)
    AIE_REQUIRES(map_data) {
  const Features& kf = *keyframe.features;
  const Features& fr = *frame.features;
  std::vector<float> diffs(fr.size(), -1.0f);
  for (size_t j = 0; j < fr.size(); ++j)
    if (source[j] >= 0) diffs[j] = angle_difference(kf.keypoints[source[j]].angle, fr.keypoints[j].angle);
  for (int j : rotation_consistency_outliers(diffs)) source[j] = -1;
  int n = 0;
  for (size_t j = 0; j < fr.size(); ++j) {
    if (source[j] < 0) continue;
    frame.map_points[j] = keyframe.map_points[source[j]];
    frame.outlier[j] = false;
    ++n;
  }
  return n;
}

}  // namespace

int search_for_initialization(const Frame& f1, const Frame& f2, std::vector<Eigen::Vector2d>& prev_matched,
                              std::vector<int>& matches12, double window, double ratio, bool check_orientation,
                              int max_level) {
  const Features& a = *f1.features;
  const Features& b = *f2.features;
  matches12.assign(a.size(), -1);
  std::vector<int> matched_distance(b.size(), std::numeric_limits<int>::max());
  std::vector<int> matches21(b.size(), -1);
  for (size_t i1 = 0; i1 < a.size(); ++i1) {
    const int level = a.keypoints[i1].octave;
    if (level > max_level) continue;
    const Eigen::Vector2d& p = prev_matched[i1];
    // Level 0 alone: to the same level; over several: to a neighbouring one, as a
    // corner's scale varies by about one level between frames.
    const int lo = max_level == 0 ? 0 : std::max(0, level - 1), hi = max_level == 0 ? 0 : level + 1;
    const std::vector<int> candidates = b.grid.query(p.x(), p.y(), window, lo, hi, b.undistorted, b.keypoints);
    int best = std::numeric_limits<int>::max(), second = best, best_i2 = -1;
    for (int i2 : candidates) {
      const int d = distance_rows(a.descriptors.ptr<uchar>(static_cast<int>(i1)), b.descriptors.ptr<uchar>(i2));
      if (matched_distance[i2] <= d) continue;
      if (d < best) {
        second = best;
        best = d;
        best_i2 = i2;
      } else if (d < second) {
        second = d;
      }
    }
    if (best_i2 < 0 || best > kMatchThresholdLow || best >= ratio * second) continue;
    if (matches21[best_i2] >= 0) matches12[matches21[best_i2]] = -1;  // a better match takes the slot
    matches12[i1] = best_i2;
    matches21[best_i2] = static_cast<int>(i1);
    matched_distance[best_i2] = best;
  }
  if (check_orientation) {
    std::vector<float> diffs(a.size(), -1.0f);
    for (size_t i1 = 0; i1 < a.size(); ++i1)
      if (matches12[i1] >= 0) diffs[i1] = angle_difference(a.keypoints[i1].angle, b.keypoints[matches12[i1]].angle);
    for (int i1 : rotation_consistency_outliers(diffs)) matches12[i1] = -1;
  }
  int n = 0;
  for (size_t i1 = 0; i1 < a.size(); ++i1)
    if (matches12[i1] >= 0) {
      prev_matched[i1] = b.undistorted[matches12[i1]];
      ++n;
    }
  return n;
}

int search_by_projection(Frame& current, const Frame& last, double radius_px, bool check_orientation) {
  const Features& cur = *current.features;
  const Features& prev = *last.features;
  const CameraGeometry& cam = *current.camera;
  const ScalePyramid& pyr = *current.pyramid;
  std::vector<float> diffs(cur.size(), -1.0f);
  int n = 0;
  for (size_t i = 0; i < last.map_points.size(); ++i) {
    const auto& mp = last.map_points[i];
    if (!mp || mp->bad || last.outlier[i]) continue;
    const Eigen::Vector3d pc = current.T_cw * mp->position;
    if (pc.z() <= 0) continue;
    const Eigen::Vector2d px = cam.project(pc);
    if (!cam.in_image(px)) continue;
    const int level = prev.keypoints[i].octave;
    const double r = radius_px * pyr.scale[level];
    const std::vector<int> candidates = cur.grid.query(px.x(), px.y(), r, std::max(0, level - 1), level + 1,
                                                       cur.undistorted, cur.keypoints);
    int best = std::numeric_limits<int>::max(), best_i = -1;
    for (int c : candidates) {
      if (current.map_points[c] && !current.map_points[c]->observations.empty()) continue;
      const int d = descriptor_distance(mp->descriptor, cur.descriptors.row(c));
      if (d < best) {
        best = d;
        best_i = c;
      }
    }
    if (best_i < 0 || best > kMatchThresholdHigh) continue;
    current.map_points[best_i] = mp;
    current.outlier[best_i] = false;
    diffs[best_i] = angle_difference(prev.keypoints[i].angle, cur.keypoints[best_i].angle);
    ++n;
  }
  if (check_orientation)
    for (int i : rotation_consistency_outliers(diffs)) {
      current.map_points[i].reset();
      --n;
    }
  return n;
}

int match_last_frame(Frame& frame, const Frame& last) {
  std::fill(frame.map_points.begin(), frame.map_points.end(), nullptr);
  int matches = search_by_projection(frame, last, kProjectionRadiusPx);
  if (matches < kMinProjectionMatches) {
    std::fill(frame.map_points.begin(), frame.map_points.end(), nullptr);
    matches = search_by_projection(frame, last, 2 * kProjectionRadiusPx);
  }
  return matches;
}

int search_by_projection(Frame& current, const std::vector<std::shared_ptr<MapPoint>>& points, double radius_px,
                         double ratio) {
  const Features& cur = *current.features;
  const CameraGeometry& cam = *current.camera;
  const ScalePyramid& pyr = *current.pyramid;
  const Eigen::Vector3d center = current.camera_center();
  int n = 0;
  for (const auto& mp : points) {
    if (!mp || mp->bad || mp->marked_for_tracking == current.id) continue;
    const Eigen::Vector3d pc = current.T_cw * mp->position;
    if (pc.z() <= 0) continue;
    const Eigen::Vector2d px = cam.project(pc);
    if (!cam.in_image(px)) continue;
    const Eigen::Vector3d ray = mp->position - center;
    const double dist = ray.norm();
    if (dist < 0.8 * mp->min_distance || dist > 1.2 * mp->max_distance) continue;
    const double view_cos = ray.dot(mp->normal) / dist;
    if (view_cos < 0.5) continue;
    ++mp->visible;  // predicted in view: the denominator of the found ratio
    const int level = mp->predict_level(dist, pyr);
    const double r = radius_px * radius_by_viewing_cos(view_cos) * pyr.scale[level];
    const std::vector<int> candidates =
        cur.grid.query(px.x(), px.y(), r, std::max(0, level - 1), level, cur.undistorted, cur.keypoints);
    int best = std::numeric_limits<int>::max(), second = best, best_i = -1, best_level = -1, second_level = -1;
    for (int c : candidates) {
      if (current.map_points[c] && !current.map_points[c]->observations.empty()) continue;
      const int d = descriptor_distance(mp->descriptor, cur.descriptors.row(c));
      if (d < best) {
        second = best;
        second_level = best_level;
        best = d;
        best_i = c;
        best_level = cur.keypoints[c].octave;
      } else if (d < second) {
        second = d;
        second_level = cur.keypoints[c].octave;
      }
    }
    if (best_i < 0 || best > kMatchThresholdHigh) continue;
    if (best_level == second_level && best > ratio * second) continue;
    current.map_points[best_i] = mp;
    current.outlier[best_i] = false;
    ++n;
  }
  return n;
}

int search_by_descriptor(const KeyFrame& keyframe, Frame& frame, double ratio) {
  const Features& kf = *keyframe.features;
  const Features& fr = *frame.features;
  std::vector<int> best_for_frame(fr.size(), std::numeric_limits<int>::max());
  std::vector<int> source(fr.size(), -1);
  std::vector<unsigned int> all(fr.size());
  std::iota(all.begin(), all.end(), 0u);
  for (size_t i = 0; i < keyframe.map_points.size(); ++i) {
    const auto& mp = keyframe.map_points[i];
    if (!mp || mp->bad) continue;
    offer_best_match(kf, static_cast<int>(i), fr, all, ratio, best_for_frame, source);
  }
  return assign_rotation_consistent(keyframe, frame, source);
}

int search_by_bow(const KeyFrame& keyframe, const aie::place::FeatureVector& keyframe_direct, Frame& frame,
                  double ratio) {
  std::fill(frame.map_points.begin(), frame.map_points.end(), nullptr);
  std::fill(frame.outlier.begin(), frame.outlier.end(), false);
  if (!keyframe.features || !frame.words) return 0;
  const Features& kf = *keyframe.features;
  const Features& fr = *frame.features;
  const aie::place::FeatureVector& frame_direct = frame.words->direct;
  std::vector<int> best_for_frame(fr.size(), std::numeric_limits<int>::max());
  std::vector<int> source(fr.size(), -1);
  // Both indexes are ordered by node: walk them together.
  auto a = keyframe_direct.begin(), b = frame_direct.begin();
  while (a != keyframe_direct.end() && b != frame_direct.end()) {
    if (a->first < b->first) {
      ++a;
      continue;
    }
    if (b->first < a->first) {
      ++b;
      continue;
    }
    for (unsigned int i : a->second) {
      if (i >= keyframe.map_points.size()) continue;
      const auto& mp = keyframe.map_points[i];
      if (!mp || mp->bad) continue;
      offer_best_match(kf, static_cast<int>(i), fr, b->second, ratio, best_for_frame, source);
    }
    ++a;
    ++b;
  }
  return assign_rotation_consistent(keyframe, frame, source);
}

int search_by_projection(Frame& frame, const KeyFrame& keyframe, double radius_px, int max_distance) {
  if (!keyframe.features) return 0;
  std::unordered_set<const MapPoint*> already;
  for (const auto& mp : frame.map_points)
    if (mp) already.insert(mp.get());
  const Features& cur = *frame.features;
  const CameraGeometry& cam = *frame.camera;
  const ScalePyramid& pyr = *frame.pyramid;
  const Eigen::Vector3d center = frame.camera_center();
  std::vector<int> chosen(cur.size(), -1);
  std::vector<int> chosen_distance(cur.size(), std::numeric_limits<int>::max());
  for (size_t i = 0; i < keyframe.map_points.size(); ++i) {
    const auto& mp = keyframe.map_points[i];
    if (!mp || mp->bad || already.count(mp.get())) continue;
    const Eigen::Vector3d pc = frame.T_cw * mp->position;
    if (pc.z() <= 0) continue;
    const Eigen::Vector2d px = cam.project(pc);
    if (!cam.in_image(px)) continue;
    const double dist = (mp->position - center).norm();
    if (dist < 0.8 * mp->min_distance || dist > 1.2 * mp->max_distance) continue;
    const int level = mp->predict_level(dist, pyr);
    const double r = radius_px * pyr.scale[level];
    int best = std::numeric_limits<int>::max(), best_j = -1;
    for (int j : cur.grid.query(px.x(), px.y(), r, std::max(0, level - 1), level + 1, cur.undistorted, cur.keypoints)) {
      if (frame.map_points[j]) continue;
      const int d = descriptor_distance(mp->descriptor, cur.descriptors.row(j));
      if (d < best) {
        best = d;
        best_j = j;
      }
    }
    if (best_j < 0 || best > max_distance || best >= chosen_distance[best_j]) continue;
    chosen[best_j] = static_cast<int>(i);
    chosen_distance[best_j] = best;
  }
  return assign_rotation_consistent(keyframe, frame, chosen);
}

std::vector<std::pair<int, int>> search_for_triangulation(const KeyFrame& kf1, const KeyFrame& kf2,
                                                          const Eigen::Matrix3d& F12, bool check_orientation) {
  const Features& a = *kf1.features;
  const Features& b = *kf2.features;
  const ScalePyramid& pyr = *kf2.pyramid;
  // Epipole of kf1's centre in kf2: matches next to it have no depth information.
  const Eigen::Vector3d c1_in_2 = kf2.T_cw * kf1.camera_center();
  const bool epipole_valid = c1_in_2.z() > 1e-9;
  const Eigen::Vector2d epipole = epipole_valid ? kf2.camera->project(c1_in_2) : Eigen::Vector2d::Zero();
  std::vector<int> free2;
  for (size_t j = 0; j < b.size(); ++j)
    if (!kf2.map_points[j] || kf2.map_points[j]->bad) free2.push_back(static_cast<int>(j));
  std::vector<int> match12(a.size(), -1), dist12(a.size(), 0);
  std::vector<int> best_for_2(b.size(), std::numeric_limits<int>::max()), source2(b.size(), -1);
  for (size_t i = 0; i < a.size(); ++i) {
    if (kf1.map_points[i] && !kf1.map_points[i]->bad) continue;
    const Eigen::Vector3d x1(a.undistorted[i].x(), a.undistorted[i].y(), 1.0);
    const Eigen::Vector3d line = F12.transpose() * x1;  // l2 = F12^T x1
    const double norm2 = line.x() * line.x() + line.y() * line.y();
    if (norm2 <= 0) continue;
    const uchar* d1 = a.descriptors.ptr<uchar>(static_cast<int>(i));
    int best = kMatchThresholdLow + 1, best_j = -1;
    for (int j : free2) {
      const Eigen::Vector2d& x2 = b.undistorted[j];
      const double num = line.x() * x2.x() + line.y() * x2.y() + line.z();
      if (num * num / norm2 >= 3.84 * pyr.sigma2[b.keypoints[j].octave]) continue;
      const int d = distance_rows(d1, b.descriptors.ptr<uchar>(j));
      if (d >= best) continue;
      if (epipole_valid && (x2 - epipole).squaredNorm() < 100.0 * pyr.scale[b.keypoints[j].octave]) continue;
      best = d;
      best_j = j;
    }
    if (best_j < 0) continue;
    if (best < best_for_2[best_j]) {
      if (source2[best_j] >= 0) match12[source2[best_j]] = -1;
      best_for_2[best_j] = best;
      source2[best_j] = static_cast<int>(i);
      match12[i] = best_j;
      dist12[i] = best;
    }
  }
  if (check_orientation) {
    std::vector<float> diffs(a.size(), -1.0f);
    for (size_t i = 0; i < a.size(); ++i)
      if (match12[i] >= 0) diffs[i] = angle_difference(a.keypoints[i].angle, b.keypoints[match12[i]].angle);
    for (int i : rotation_consistency_outliers(diffs)) match12[i] = -1;
  }
  std::vector<std::pair<int, int>> pairs;
  for (size_t i = 0; i < a.size(); ++i)
    if (match12[i] >= 0) pairs.push_back({static_cast<int>(i), match12[i]});
  return pairs;
}

int fuse(Map& map, KeyFrame& kf, const std::vector<std::shared_ptr<MapPoint>>& points, double radius_px,
         std::vector<MapPoint*>* unmatched_in_view) {
  const Features& f = *kf.features;
  const CameraGeometry& cam = *kf.camera;
  const ScalePyramid& pyr = *kf.pyramid;
  const Eigen::Vector3d center = kf.camera_center();
  int n = 0;
  for (const auto& mp : points) {
    if (!mp || mp->bad || mp->observations.count(kf.id)) continue;
    const Eigen::Vector3d pc = kf.T_cw * mp->position;
    if (pc.z() <= 0) continue;
    const Eigen::Vector2d px = cam.project(pc);
    if (!cam.in_image(px)) continue;
    const Eigen::Vector3d ray = mp->position - center;
    const double dist = ray.norm();
    if (dist < 0.8 * mp->min_distance || dist > 1.2 * mp->max_distance) continue;
    if (ray.dot(mp->normal) < 0.5 * dist) continue;
    const int level = mp->predict_level(dist, pyr);
    const double r = radius_px * pyr.scale[level];
    const std::vector<int> candidates =
        f.grid.query(px.x(), px.y(), r, std::max(0, level - 1), level, f.undistorted, f.keypoints);
    int best = std::numeric_limits<int>::max(), best_i = -1;
    for (int c : candidates) {
      const double e2 = (f.undistorted[c] - px).squaredNorm();
      if (e2 * pyr.inv_sigma2[f.keypoints[c].octave] > 5.99) continue;
      const int d = descriptor_distance(mp->descriptor, f.descriptors.row(c));
      if (d < best) {
        best = d;
        best_i = c;
      }
    }
    if (best_i < 0 || best > kMatchThresholdLow) {
      if (unmatched_in_view) unmatched_in_view->push_back(mp.get());
      continue;
    }
    const std::shared_ptr<MapPoint> existing = kf.map_points[best_i];
    if (existing && !existing->bad) {
      if (existing->observations.size() >= mp->observations.size()) {
        map.replace_point(mp.get(), existing);
      } else {
        map.replace_point(existing.get(), mp);
      }
    } else {
      kf.map_points[best_i] = mp;
      mp->add_observation(&kf, best_i);
    }
    ++n;
  }
  return n;
}

}  // namespace aie::slam
