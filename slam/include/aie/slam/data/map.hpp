// A map owns its keyframes and points; erasing them from the map frees them
// once no frame refers to them. The atlas holds every map of a session (part 2
// of the SLAM issue adds relocalisation, loop closing and merging on top).
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "aie/slam/data/keyframe.hpp"
#include "aie/slam/data/map_lock.hpp"

namespace aie::slam {

class Map {
 public:
  explicit Map(uint64_t id) : id(id) {}
  const uint64_t id;
  // Guards every keyframe and map point of this map (coarse lock: tracking
  // holds it for a frame, local mapping for each of its steps); holding it is
  // the map_data role of the annotations (data/map_lock.hpp).
  mutable MapMutex mutex;
  // The map was started from matches over every pyramid level: level 0 could
  // not match two frames, so its corners are noise here and the coarse
  // levels carry the map (Config::coarse_start_parallax_power).
  bool coarse_start AIE_GUARDED_BY(map_data) = false;
  // Tracking left it as collapsing (Config::detect_map_collapse): its recent
  // keyframes are wrong, so it is no target for relocalisation or a merge.
  std::atomic<bool> collapsed{false};
  // Loop corrections and merges that moved its keyframes so far: statistics
  // taken at different counts are in different frames (the map-health
  // monitor compares keyframes only within one).
  uint64_t corrections AIE_GUARDED_BY(map_data) = 0;

  void add_keyframe(const std::shared_ptr<KeyFrame>& keyframe) AIE_REQUIRES(map_data);
  void add_point(const std::shared_ptr<MapPoint>& point) AIE_REQUIRES(map_data);
  // Marks the point bad and removes it from every keyframe and from the map.
  void erase_point(MapPoint* point) AIE_REQUIRES(map_data);
  // Marks the keyframe bad, removes its observations (points left with fewer than
  // two are erased), its covisibility edges, re-parents its children and drops it.
  // It releases its features and point slots; what stays (for trajectory records
  // that refer to it) is its parent link and its pose relative to the parent.
  void erase_keyframe(KeyFrame* keyframe) AIE_REQUIRES(map_data);
  // Removes one observation; the point is erased when fewer than two remain.
  void erase_observation(KeyFrame* keyframe, int index) AIE_REQUIRES(map_data);
  // Puts `keep` in every slot of `drop` and erases `drop`.
  void replace_point(MapPoint* drop, const std::shared_ptr<MapPoint>& keep) AIE_REQUIRES(map_data);

  // Takes every keyframe and point of `from` (a merge: the caller has moved
  // them into this map's frame and holds both maps' mutexes); `from` is left
  // empty. This map's origin keyframe stays the origin.
  void take_all(Map& from) AIE_REQUIRES(map_data);

  // Drops everything (a failed initialisation).
  void clear() AIE_REQUIRES(map_data);

  const std::map<uint64_t, std::shared_ptr<KeyFrame>>& keyframes() const AIE_REQUIRES(map_data) { return keyframes_; }
  const std::map<uint64_t, std::shared_ptr<MapPoint>>& points() const AIE_REQUIRES(map_data) { return points_; }
  std::shared_ptr<KeyFrame> keyframe(uint64_t id) const AIE_REQUIRES(map_data);
  std::shared_ptr<MapPoint> point(uint64_t id) const AIE_REQUIRES(map_data);
  uint64_t origin_keyframe_id AIE_GUARDED_BY(map_data) = 0;
  int keyframes_culled AIE_GUARDED_BY(map_data) = 0;
  int points_culled AIE_GUARDED_BY(map_data) = 0;

 private:
  std::map<uint64_t, std::shared_ptr<KeyFrame>> keyframes_ AIE_GUARDED_BY(map_data);
  std::map<uint64_t, std::shared_ptr<MapPoint>> points_ AIE_GUARDED_BY(map_data);
};

// Tracking creates the maps; the System readers list them from any thread,
// so the list has a lock of its own (a leaf: nothing is locked under it).
class Atlas {
 public:
  // Starts a new map and makes it the active one.
  std::shared_ptr<Map> create_map() AIE_EXCLUDES(mutex_);
  std::shared_ptr<Map> active_map() const AIE_EXCLUDES(mutex_);
  // Makes an existing map the active one again (relocalised into it).
  void set_active(const std::shared_ptr<Map>& map) AIE_EXCLUDES(mutex_);
  // Drops a map merged into another (it is empty by then).
  void remove_map(const std::shared_ptr<Map>& map) AIE_EXCLUDES(mutex_);
  // A copy, in the order of creation.
  std::vector<std::shared_ptr<Map>> maps() const AIE_EXCLUDES(mutex_);
  size_t map_count() const AIE_EXCLUDES(mutex_);
  // Ids are per session (not global) so that two systems in one process are
  // each deterministic.
  uint64_t next_keyframe_id() { return next_keyframe_id_++; }
  uint64_t next_point_id() { return next_point_id_++; }
  uint64_t peek_next_keyframe_id() const { return next_keyframe_id_.load(); }
  uint64_t peek_next_point_id() const { return next_point_id_.load(); }
  // Replaces every map by loaded ones (a saved atlas, before the first
  // frame); new ids continue after the loaded ones.
  void adopt(std::vector<std::shared_ptr<Map>> maps, std::shared_ptr<Map> active, uint64_t next_keyframe_id,
             uint64_t next_point_id) AIE_EXCLUDES(mutex_);

 private:
  mutable Mutex mutex_;
  std::vector<std::shared_ptr<Map>> maps_ AIE_GUARDED_BY(mutex_);
  std::shared_ptr<Map> active_ AIE_GUARDED_BY(mutex_);
  uint64_t next_map_id_ AIE_GUARDED_BY(mutex_) = 0;
  std::atomic<uint64_t> next_keyframe_id_{0}, next_point_id_{0};  // tracking and local mapping both create
};

}  // namespace aie::slam
