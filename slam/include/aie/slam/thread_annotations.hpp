// Clang's thread-safety annotations, so that the core's locking rules are
// checked by the compiler (-Wthread-safety in scripts/thread-safety) instead
// of living in comments (docs/design/0005-map-ownership-and-locking.md).
// Other compilers see nothing.
#pragma once

#include <mutex>

#if defined(__clang__)
#define AIE_THREAD_ANNOTATION(x) __attribute__((x))
#else
#define AIE_THREAD_ANNOTATION(x)
#endif

#define AIE_CAPABILITY(name) AIE_THREAD_ANNOTATION(capability(name))
#define AIE_SCOPED_CAPABILITY AIE_THREAD_ANNOTATION(scoped_lockable)
#define AIE_GUARDED_BY(x) AIE_THREAD_ANNOTATION(guarded_by(x))
#define AIE_PT_GUARDED_BY(x) AIE_THREAD_ANNOTATION(pt_guarded_by(x))
#define AIE_REQUIRES(...) AIE_THREAD_ANNOTATION(requires_capability(__VA_ARGS__))
#define AIE_ACQUIRE(...) AIE_THREAD_ANNOTATION(acquire_capability(__VA_ARGS__))
#define AIE_RELEASE(...) AIE_THREAD_ANNOTATION(release_capability(__VA_ARGS__))
#define AIE_EXCLUDES(...) AIE_THREAD_ANNOTATION(locks_excluded(__VA_ARGS__))
#define AIE_RETURN_CAPABILITY(x) AIE_THREAD_ANNOTATION(lock_returned(x))
#define AIE_NO_THREAD_SAFETY_ANALYSIS AIE_THREAD_ANNOTATION(no_thread_safety_analysis)

namespace aie::slam {

// A std::mutex that the analysis knows as a capability: fields name it in
// AIE_GUARDED_BY. Waits go through std::condition_variable_any on a MutexLock.
class AIE_CAPABILITY("mutex") Mutex {
 public:
  // The bodies are the primitive the analysis trusts: libstdc++'s std::mutex
  // carries no annotations of its own.
  void lock() AIE_ACQUIRE() AIE_NO_THREAD_SAFETY_ANALYSIS { mutex_.lock(); }
  void unlock() AIE_RELEASE() AIE_NO_THREAD_SAFETY_ANALYSIS { mutex_.unlock(); }

 private:
  std::mutex mutex_;
};

// std::unique_lock for a Mutex: held from construction to destruction, except
// between an unlock() and the next lock() (a condition variable's wait does
// both).
class AIE_SCOPED_CAPABILITY MutexLock {
 public:
  explicit MutexLock(Mutex& mutex) AIE_ACQUIRE(mutex) : mutex_(mutex) { mutex_.lock(); }
  ~MutexLock() AIE_RELEASE() {
    if (held_) mutex_.unlock();
  }
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;
  void lock() AIE_ACQUIRE() {
    mutex_.lock();
    held_ = true;
  }
  void unlock() AIE_RELEASE() {
    mutex_.unlock();
    held_ = false;
  }

 private:
  Mutex& mutex_;
  bool held_ = true;
};

}  // namespace aie::slam
