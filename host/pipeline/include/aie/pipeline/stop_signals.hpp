// Ctrl-C and `kill` stop a run cleanly: SIGINT and SIGTERM set a flag that
// the frame loop reads before each frame (RunOptions::stop_signal), and the
// first of them gives both signals back their default action, so that a
// second one ends the process at once.
#pragma once

#include <atomic>
#include <csignal>

namespace aie::pipeline {

class StopSignals {
 public:
  StopSignals();   // installs the handlers; one StopSignals at a time
  ~StopSignals();  // puts the previous handlers back
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  // 0 until SIGINT or SIGTERM arrives, then that signal's number.
  const std::atomic<int>& received() const;

 private:
  struct sigaction previous_int_ {}, previous_term_ {};
};

}  // namespace aie::pipeline
