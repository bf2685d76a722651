// The lock of a map's data, as the thread-safety analysis sees it
// (docs/design/0005-map-ownership-and-locking.md). Keyframes and points do not
// point to their map, so the analysis cannot tell which map's mutex guards a
// field: every field of map data is guarded by one role, `map_data`, "holding
// the mutex of the map this data belongs to". Taking a map's MapMutex grants
// the role; that it is the mutex of the map being touched stays the caller's
// rule (each step works on the one map it locked).
#pragma once

#include <cstdint>
#include <mutex>

#include "aie/slam/thread_annotations.hpp"

namespace aie::slam {

class AIE_CAPABILITY("map data") MapDataRole {};
// Never locked itself: MapMutex and MapLock acquire and release it.
extern MapDataRole map_data;

// A map's mutex (Map::mutex).
class MapMutex {
 public:
  // The bodies are the primitive the analysis trusts: the std::mutex they
  // lock is what the role stands for.
  void lock() AIE_ACQUIRE(map_data) AIE_NO_THREAD_SAFETY_ANALYSIS { mutex_.lock(); }
  void unlock() AIE_RELEASE(map_data) AIE_NO_THREAD_SAFETY_ANALYSIS { mutex_.unlock(); }

 private:
  std::mutex mutex_;
};

// Holds a map's mutex for a scope; unlock() and lock() let tracking release it
// while it waits for local mapping.
class AIE_SCOPED_CAPABILITY MapLock {
 public:
  explicit MapLock(MapMutex& mutex) AIE_ACQUIRE(map_data) : mutex_(mutex) { mutex_.lock(); }
  ~MapLock() AIE_RELEASE() {
    if (held_) mutex_.unlock();
  }
  MapLock(const MapLock&) = delete;
  MapLock& operator=(const MapLock&) = delete;
  void lock() AIE_ACQUIRE() {
    mutex_.lock();
    held_ = true;
  }
  void unlock() AIE_RELEASE() {
    mutex_.unlock();
    held_ = false;
  }

 private:
  MapMutex& mutex_;
  bool held_ = true;
};

// Holds two maps' mutexes for a scope (map merging, the one place that
// touches two maps at once), always taken in the order of the maps' ids so
// that two such scopes cannot deadlock; the analysis sees one map_data role.
class AIE_SCOPED_CAPABILITY MapPairLock {
 public:
  MapPairLock(MapMutex& first, uint64_t first_id, MapMutex& second, uint64_t second_id) AIE_ACQUIRE(map_data)
      AIE_NO_THREAD_SAFETY_ANALYSIS : a_(first_id <= second_id ? first : second),
                                      b_(first_id <= second_id ? second : first) {
    a_.lock();
    if (&b_ != &a_) b_.lock();
  }
  ~MapPairLock() AIE_RELEASE() AIE_NO_THREAD_SAFETY_ANALYSIS {
    if (&b_ != &a_) b_.unlock();
    a_.unlock();
  }
  MapPairLock(const MapPairLock&) = delete;
  MapPairLock& operator=(const MapPairLock&) = delete;

 private:
  MapMutex& a_;
  MapMutex& b_;
};

}  // namespace aie::slam
