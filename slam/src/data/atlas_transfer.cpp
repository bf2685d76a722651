#include "aie/slam/data/atlas_transfer.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <set>
#include <string>
#include <unordered_map>

namespace aie::slam {

namespace {

std::string id_text(uint64_t id) { return std::to_string(static_cast<unsigned long long>(id)); }

bool finite_pose(const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = T.rotation();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 && R.determinant() > 0;
}

// The checks of one map; `kf_ids` and `point_ids` hold every id of the atlas
// so far, as ids are unique across maps.
std::string validate_map(const MapSnapshot& m, const AtlasSnapshot& a, std::set<uint64_t>& kf_ids,
                         std::set<uint64_t>& point_ids) {
  const std::string where = "map " + id_text(m.id) + ": ";
  if (m.keyframes.empty()) return where + "no keyframes";
  std::unordered_map<uint64_t, const KeyFrameSnapshot*> kfs;
  std::unordered_map<uint64_t, const MapPointSnapshot*> points;
  for (const auto& k : m.keyframes) {
    if (k.id >= a.next_keyframe_id) return where + "keyframe " + id_text(k.id) + " is not below next_keyframe_id";
    if (!kf_ids.insert(k.id).second) return where + "keyframe " + id_text(k.id) + " twice";
    kfs[k.id] = &k;
  }
  for (const auto& p : m.points) {
    if (p.id >= a.next_point_id) return where + "point " + id_text(p.id) + " is not below next_point_id";
    if (!point_ids.insert(p.id).second) return where + "point " + id_text(p.id) + " twice";
    points[p.id] = &p;
  }
  if (!kfs.count(m.origin_keyframe_id)) return where + "its origin keyframe is not in it";
  for (const auto& k : m.keyframes) {
    const std::string kw = where + "keyframe " + id_text(k.id) + ": ";
    const size_t n = k.keypoints.size();
    if (!std::isfinite(k.timestamp)) return kw + "timestamp not finite";
    if (!finite_pose(k.T_cw)) return kw + "pose is not a finite rigid motion";
    if (k.descriptors.rows != static_cast<int>(n) || (n > 0 && (k.descriptors.cols != 32 || k.descriptors.type() != CV_8U)))
      return kw + "descriptors are not " + std::to_string(n) + " x 32 bytes";
    if (k.point_of_keypoint.size() != n) return kw + "point slots do not match the keypoints";
    for (const auto& kp : k.keypoints)
      if (!std::isfinite(kp.pt.x) || !std::isfinite(kp.pt.y) || !std::isfinite(kp.angle) || !std::isfinite(kp.size) ||
          !std::isfinite(kp.response) || kp.octave < 0 || kp.octave >= a.features.levels)
        return kw + "a keypoint is not finite or its level is not in the pyramid";
    for (size_t i = 0; i < n; ++i) {
      const int64_t pid = k.point_of_keypoint[i];
      if (pid < 0) continue;
      auto it = points.find(static_cast<uint64_t>(pid));
      if (it == points.end()) return kw + "keypoint " + std::to_string(i) + " sees a point not in the map";
      auto obs = it->second->observations.find(k.id);
      if (obs == it->second->observations.end() || obs->second != static_cast<int>(i))
        return kw + "point " + std::to_string(pid) + " does not record keypoint " + std::to_string(i);
    }
    if (k.has_parent) {
      if (k.parent_id == k.id || !kfs.count(k.parent_id)) return kw + "its parent is not another keyframe of the map";
      // The spanning tree has no cycle: the parent chain ends within the map's size.
      const KeyFrameSnapshot* up = &k;
      size_t steps = 0;
      while (up->has_parent && steps++ <= m.keyframes.size()) {
        auto p = kfs.find(up->parent_id);
        if (p == kfs.end()) break;
        up = p->second;
      }
      if (up->has_parent) return kw + "its parent links form a cycle";
    }
    for (const auto& [nid, w] : k.covisibility)
      if (nid == k.id || !kfs.count(nid) || w <= 0) return kw + "a covisibility edge is not to another keyframe of the map";
  }
  for (const auto& p : m.points) {
    const std::string pw = where + "point " + id_text(p.id) + ": ";
    if (!p.position.allFinite() || !p.normal.allFinite() || !std::isfinite(p.min_distance) ||
        !std::isfinite(p.max_distance) || p.min_distance < 0 || p.max_distance < 0)
      return pw + "position, normal or depth range not finite";
    if (p.descriptor.rows != 1 || p.descriptor.cols != 32 || p.descriptor.type() != CV_8U)
      return pw + "descriptor is not 32 bytes";
    if (p.observations.empty()) return pw + "no observation";
    // Culling divides found by visible: a point was seen once when it was made.
    if (p.visible < 1 || p.found < 0)
      return pw + "its visible / found counts (" + std::to_string(p.visible) + " / " + std::to_string(p.found) +
             ") are not those of a point seen at least once";
    if (p.old_views_without_twin < 0)
      return pw + "old_views_without_twin is negative (" + std::to_string(p.old_views_without_twin) + ")";
    if (!kfs.count(p.reference_keyframe_id)) return pw + "its reference keyframe is not in the map";
    for (const auto& [kid, index] : p.observations) {
      auto k = kfs.find(kid);
      if (k == kfs.end() || index < 0 || static_cast<size_t>(index) >= k->second->keypoints.size() ||
          k->second->point_of_keypoint[index] != static_cast<int64_t>(p.id))
        return pw + "an observation does not match its keyframe's point slot";
    }
  }
  return "";
}

}  // namespace

std::string validate(const AtlasSnapshot& a) {
  const auto& c = a.camera;
  if (c.width <= 0 || c.height <= 0 || !(c.fx > 0) || !(c.fy > 0) || !std::isfinite(c.fx) || !std::isfinite(c.fy) ||
      !std::isfinite(c.cx) || !std::isfinite(c.cy) || !std::isfinite(c.k1) || !std::isfinite(c.k2) ||
      !std::isfinite(c.p1) || !std::isfinite(c.p2) || !std::isfinite(c.k3))
    return "camera is not a camera";
  if (a.features.levels < 1 || a.features.levels > 16 || !(a.features.scale_factor > 1 && a.features.scale_factor < 2.5))
    return "feature pyramid is not one the core makes";
  if (a.maps.empty()) return "no map";
  std::set<uint64_t> map_ids, kf_ids, point_ids;
  bool active_found = false;
  for (const auto& m : a.maps) {
    if (!map_ids.insert(m.id).second) return "map " + id_text(m.id) + " twice";
    active_found = active_found || m.id == a.active_map_id;
    std::string error = validate_map(m, a, kf_ids, point_ids);
    if (!error.empty()) return error;
  }
  if (!active_found) return "the active map is not in the atlas";
  return "";
}

std::string incompatibility(const AtlasSnapshot& a, const aie::camera::PinholeCamera& run, const Config& config,
                            const aie::place::Vocabulary* vocabulary) {
  const auto& c = a.camera;
  std::ostringstream o;
  o.precision(10);
  if (c.width != run.width || c.height != run.height) {
    o << "it was made with a " << c.width << "x" << c.height << " camera, this run's is " << run.width << "x"
      << run.height;
    return o.str();
  }
  // Intrinsics within a millionth: a calibration written to text and read back is the same camera.
  auto same = [](double x, double y) { return std::abs(x - y) <= 1e-6 * std::max(1.0, std::abs(y)); };
  if (!same(c.fx, run.fx) || !same(c.fy, run.fy) || !same(c.cx, run.cx) || !same(c.cy, run.cy) ||
      !same(c.k1, run.k1) || !same(c.k2, run.k2) || !same(c.p1, run.p1) || !same(c.p2, run.p2) || !same(c.k3, run.k3)) {
    o << "it was made with another camera (fx fy cx cy " << c.fx << ' ' << c.fy << ' ' << c.cx << ' ' << c.cy
      << ", k1 k2 p1 p2 k3 " << c.k1 << ' ' << c.k2 << ' ' << c.p1 << ' ' << c.p2 << ' ' << c.k3 << "; this run's: "
      << run.fx << ' ' << run.fy << ' ' << run.cx << ' ' << run.cy << ", " << run.k1 << ' ' << run.k2 << ' ' << run.p1
      << ' ' << run.p2 << ' ' << run.k3 << ")";
    return o.str();
  }
  if (a.features.levels != config.levels || a.features.scale_factor != config.scale_factor) {
    o << "its features have " << a.features.levels << " levels at factor " << a.features.scale_factor
      << ", this run's " << config.levels << " at " << config.scale_factor;
    return o.str();
  }
  if (!vocabulary || vocabulary->empty()) return "this run has no vocabulary to relocalise with (slam.vocabulary)";
  if (a.vocabulary_hash != vocabulary->hash()) {
    o << std::hex << "its words are of another vocabulary (hash " << a.vocabulary_hash << ", this run's "
      << vocabulary->hash() << ")";
    return o.str();
  }
  return "";
}

std::shared_ptr<const Features> make_features(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors,
                                              const CameraGeometry& camera) {
  auto features = std::make_shared<Features>();
  features->keypoints = std::move(keypoints);
  features->descriptors = std::move(descriptors);
  features->undistorted.reserve(features->keypoints.size());
  const bool distorted = camera.camera.has_distortion();
  for (const auto& kp : features->keypoints) {
    const Eigen::Vector2d px(kp.pt.x, kp.pt.y);
    features->undistorted.push_back(distorted ? camera.camera.undistort(px) : px);
  }
  features->grid.build(features->undistorted, camera);
  return features;
}

AtlasSnapshot snapshot_atlas(const Atlas& atlas) {
  AtlasSnapshot a;
  const std::shared_ptr<Map> active = atlas.active_map();
  bool active_saved = false;
  for (const auto& map : atlas.maps()) {
    MapLock lock(map->mutex);
    if (map->keyframes().empty()) continue;  // a map whose start failed, or the one the first frames wait in
    MapSnapshot m;
    m.id = map->id;
    m.origin_keyframe_id = map->origin_keyframe_id;
    m.coarse_start = map->coarse_start;
    for (const auto& [kid, kf] : map->keyframes()) {
      if (kf->bad || !kf->features) continue;
      KeyFrameSnapshot k;
      k.id = kf->id;
      k.frame_id = kf->frame_id;
      k.timestamp = kf->timestamp;
      k.T_cw = kf->T_cw;
      k.keypoints = kf->features->keypoints;
      k.descriptors = kf->features->descriptors.clone();
      k.point_of_keypoint.assign(kf->map_points.size(), -1);
      for (size_t i = 0; i < kf->map_points.size(); ++i)
        if (kf->map_points[i] && !kf->map_points[i]->bad) k.point_of_keypoint[i] = static_cast<int64_t>(kf->map_points[i]->id);
      if (kf->parent && !kf->parent->bad) {
        k.has_parent = true;
        k.parent_id = kf->parent->id;
      }
      for (const auto& [nid, edge] : kf->covisibility)
        if (!edge.first->bad) k.covisibility[nid] = edge.second;
      if (kf->words) k.bow.insert(kf->words->bow.begin(), kf->words->bow.end());
      m.keyframes.push_back(std::move(k));
    }
    for (const auto& [pid, mp] : map->points()) {
      if (mp->bad) continue;
      MapPointSnapshot p;
      p.id = mp->id;
      p.first_keyframe_id = mp->first_keyframe_id;
      p.reference_keyframe_id = mp->reference_keyframe ? mp->reference_keyframe->id : 0;
      p.position = mp->position;
      p.normal = mp->normal;
      p.min_distance = mp->min_distance;
      p.max_distance = mp->max_distance;
      p.descriptor = mp->descriptor.clone();
      p.visible = mp->visible;
      p.found = mp->found;
      p.old_views_without_twin = mp->old_views_without_twin;
      for (const auto& [kid, obs] : mp->observations)
        if (!obs.first->bad) p.observations[kid] = obs.second;
      m.points.push_back(std::move(p));
    }
    // The active map may be one without keyframes: the last saved one then stands for it.
    if (!active_saved) a.active_map_id = m.id;
    active_saved = active_saved || map == active;
    a.maps.push_back(std::move(m));
  }
  a.next_keyframe_id = atlas.peek_next_keyframe_id();
  a.next_point_id = atlas.peek_next_point_id();
  return a;
}

int restore_atlas(const AtlasSnapshot& a, Atlas& atlas, const std::shared_ptr<const CameraGeometry>& camera,
                  const std::shared_ptr<const ScalePyramid>& pyramid, const aie::place::Vocabulary* vocabulary,
                  KeyFrameDatabase* database) {
  std::vector<std::shared_ptr<Map>> maps;
  std::shared_ptr<Map> active;
  int made = 0;
  for (const MapSnapshot& m : a.maps) {
    auto map = std::make_shared<Map>(m.id);
    MapLock lock(map->mutex);
    map->coarse_start = m.coarse_start;
    std::unordered_map<uint64_t, std::shared_ptr<KeyFrame>> kfs;
    for (const KeyFrameSnapshot& k : m.keyframes) {
      Frame frame;
      frame.id = k.frame_id;
      frame.timestamp = k.timestamp;
      frame.camera = camera;
      frame.pyramid = pyramid;
      frame.features = make_features(k.keypoints, k.descriptors.clone(), *camera);
      frame.map_points.assign(frame.size(), nullptr);
      frame.outlier.assign(frame.size(), false);
      frame.T_cw = k.T_cw;
      auto kf = std::make_shared<KeyFrame>(k.id, m.id, frame);
      map->add_keyframe(kf);
      kfs[k.id] = kf;
      ++made;
    }
    map->origin_keyframe_id = m.origin_keyframe_id;
    std::unordered_map<uint64_t, std::shared_ptr<MapPoint>> points;
    for (const MapPointSnapshot& p : m.points) {
      auto mp = std::make_shared<MapPoint>(p.id, m.id, p.position, kfs.at(p.reference_keyframe_id).get(),
                                           p.first_keyframe_id);
      mp->normal = p.normal;
      mp->min_distance = p.min_distance;
      mp->max_distance = p.max_distance;
      mp->descriptor = p.descriptor.clone();
      mp->visible = p.visible;
      mp->found = p.found;
      mp->old_views_without_twin = p.old_views_without_twin;
      for (const auto& [kid, index] : p.observations) mp->add_observation(kfs.at(kid).get(), index);
      map->add_point(mp);
      points[p.id] = mp;
    }
    for (const KeyFrameSnapshot& k : m.keyframes) {
      KeyFrame& kf = *kfs.at(k.id);
      for (size_t i = 0; i < k.point_of_keypoint.size(); ++i)
        if (k.point_of_keypoint[i] >= 0) kf.map_points[i] = points.at(static_cast<uint64_t>(k.point_of_keypoint[i]));
      for (const auto& [nid, w] : k.covisibility) kf.covisibility[nid] = {kfs.at(nid).get(), w};
      if (k.has_parent) {
        kf.parent = kfs.at(k.parent_id);
        kf.parent->children[kf.id] = &kf;
      }
    }
    // The words, as local mapping computes them for a keyframe it takes.
    if (vocabulary && database)
      for (const KeyFrameSnapshot& k : m.keyframes) {
        const std::shared_ptr<KeyFrame>& kf = kfs.at(k.id);
        kf->words = compute_words(*vocabulary, kf->features->descriptors);
        database->add(map, kf, kf->words);
      }
    if (m.id == a.active_map_id) active = map;
    maps.push_back(std::move(map));
  }
  atlas.adopt(std::move(maps), active, a.next_keyframe_id, a.next_point_id);
  return made;
}

}  // namespace aie::slam
