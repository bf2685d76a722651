#include "aie/slam/data/map.hpp"

#include <algorithm>

namespace aie::slam {

MapDataRole map_data;

void Map::add_keyframe(const std::shared_ptr<KeyFrame>& keyframe) {
  if (keyframes_.empty()) origin_keyframe_id = keyframe->id;
  keyframes_[keyframe->id] = keyframe;
}

void Map::add_point(const std::shared_ptr<MapPoint>& point) { points_[point->id] = point; }

std::shared_ptr<KeyFrame> Map::keyframe(uint64_t kid) const {
  auto it = keyframes_.find(kid);
  return it == keyframes_.end() ? nullptr : it->second;
}

std::shared_ptr<MapPoint> Map::point(uint64_t pid) const {
  auto it = points_.find(pid);
  return it == points_.end() ? nullptr : it->second;
}

void Map::erase_point(MapPoint* point) {
  if (point->bad) return;
  point->bad = true;
  // Keep the object alive until the end of this function: the slots below may hold the last reference.
  std::shared_ptr<MapPoint> keep_alive = this->point(point->id);
  for (const auto& [kid, obs] : point->observations) {
    auto& slot = obs.first->map_points[obs.second];
    if (slot.get() == point) slot.reset();
  }
  point->observations.clear();
  if (points_.erase(point->id)) ++points_culled;
}

void Map::erase_observation(KeyFrame* keyframe, int index) {
  std::shared_ptr<MapPoint> point = keyframe->map_points[index];
  if (!point) return;
  keyframe->map_points[index].reset();
  auto it = point->observations.find(keyframe->id);
  if (it != point->observations.end() && it->second.second == index) point->observations.erase(it);
  if (point->observations.size() < 2) {
    erase_point(point.get());
  } else if (point->reference_keyframe == keyframe) {
    point->reference_keyframe = point->observations.begin()->second.first;
    point->update_normal_and_depth();
  }
}

void Map::replace_point(MapPoint* drop, const std::shared_ptr<MapPoint>& keep) {
  if (drop == keep.get() || drop->bad) return;
  std::shared_ptr<MapPoint> keep_alive = this->point(drop->id);
  for (const auto& [kid, obs] : drop->observations) {
    KeyFrame* kf = obs.first;
    if (keep->observations.count(kid)) {
      kf->map_points[obs.second].reset();  // the keyframe already sees `keep` elsewhere
    } else {
      kf->map_points[obs.second] = keep;
      keep->add_observation(kf, obs.second);
    }
  }
  keep->visible += drop->visible;
  keep->found += drop->found;
  drop->observations.clear();
  drop->bad = true;
  points_.erase(drop->id);
  keep->compute_distinctive_descriptor();
}

void Map::erase_keyframe(KeyFrame* keyframe) {
  if (keyframe->bad || keyframe->id == origin_keyframe_id) return;
  std::shared_ptr<KeyFrame> keep_alive = this->keyframe(keyframe->id);
  for (const auto& [nid, entry] : keyframe->covisibility) entry.first->erase_connection(keyframe->id);
  keyframe->covisibility.clear();
  for (size_t i = 0; i < keyframe->map_points.size(); ++i) erase_observation(keyframe, static_cast<int>(i));
  // Children move to this keyframe's parent: the tree stays acyclic and connected.
  std::shared_ptr<KeyFrame> parent = keyframe->parent;
  if (parent) {
    parent->children.erase(keyframe->id);
    keyframe->T_c_parent_at_cull = keyframe->T_cw * parent->T_cw.inverse();
  }
  for (const auto& [cid, child] : keyframe->children) {
    child->parent = parent;
    if (parent) parent->children[cid] = child;
  }
  keyframe->children.clear();
  keyframe->bad = true;
  // What is left is what the trajectory needs: the parent link and the pose relative to it.
  std::vector<std::shared_ptr<MapPoint>>().swap(keyframe->map_points);
  keyframe->features.reset();
  if (keyframes_.erase(keyframe->id)) ++keyframes_culled;
}

void Map::take_all(Map& from) {
  for (const auto& [kid, kf] : from.keyframes_) keyframes_[kid] = kf;
  for (const auto& [pid, mp] : from.points_) points_[pid] = mp;
  keyframes_culled += from.keyframes_culled;
  points_culled += from.points_culled;
  from.keyframes_.clear();
  from.points_.clear();
}

void Map::clear() {
  coarse_start = false;
  for (auto& [kid, kf] : keyframes_) {
    std::vector<std::shared_ptr<MapPoint>>().swap(kf->map_points);
    kf->features.reset();
    kf->covisibility.clear();
    kf->children.clear();
    kf->parent.reset();
    kf->bad = true;
  }
  for (auto& [pid, mp] : points_) {
    mp->observations.clear();
    mp->bad = true;
  }
  keyframes_.clear();
  points_.clear();
}

std::shared_ptr<Map> Atlas::create_map() {
  MutexLock lock(mutex_);
  active_ = std::make_shared<Map>(next_map_id_++);
  maps_.push_back(active_);
  return active_;
}

std::shared_ptr<Map> Atlas::active_map() const {
  MutexLock lock(mutex_);
  return active_;
}

void Atlas::set_active(const std::shared_ptr<Map>& map) {
  MutexLock lock(mutex_);
  active_ = map;
}

void Atlas::remove_map(const std::shared_ptr<Map>& map) {
  MutexLock lock(mutex_);
  maps_.erase(std::remove(maps_.begin(), maps_.end(), map), maps_.end());
}

std::vector<std::shared_ptr<Map>> Atlas::maps() const {
  MutexLock lock(mutex_);
  return maps_;
}

void Atlas::adopt(std::vector<std::shared_ptr<Map>> maps, std::shared_ptr<Map> active, uint64_t next_keyframe_id,
                  uint64_t next_point_id) {
  MutexLock lock(mutex_);
  next_map_id_ = 0;
  for (const auto& m : maps) next_map_id_ = std::max(next_map_id_, m->id + 1);
  maps_ = std::move(maps);
  active_ = std::move(active);
  next_keyframe_id_ = next_keyframe_id;
  next_point_id_ = next_point_id;
}

size_t Atlas::map_count() const {
  MutexLock lock(mutex_);
  return maps_.size();
}

}  // namespace aie::slam
