// Accumulated wall time per pipeline step, for the bench's profile.
#pragma once

#include <chrono>
#include <map>
#include <string>

#include "aie/slam/thread_annotations.hpp"

namespace aie::slam {

class StepTimes {
 public:
  void add(const std::string& step, double ms) AIE_EXCLUDES(mutex_) {
    MutexLock lock(mutex_);
    auto& e = totals_[step];
    e.first += ms;
    ++e.second;
  }
  // step -> (total ms, calls)
  std::map<std::string, std::pair<double, int>> totals() const AIE_EXCLUDES(mutex_) {
    MutexLock lock(mutex_);
    return totals_;
  }

 private:
  mutable Mutex mutex_;
  std::map<std::string, std::pair<double, int>> totals_ AIE_GUARDED_BY(mutex_);
};

class ScopedStep {
 public:
  ScopedStep(StepTimes& times, const char* step) : times_(times), step_(step), start_(std::chrono::steady_clock::now()) {}
  ~ScopedStep() {
    times_.add(step_, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count());
  }
  ScopedStep(const ScopedStep&) = delete;
  ScopedStep& operator=(const ScopedStep&) = delete;

 private:
  StepTimes& times_;
  const char* step_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace aie::slam
