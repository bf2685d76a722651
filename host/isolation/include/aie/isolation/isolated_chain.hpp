// The enhancement chain (classifier, fusion and enhancers: the whole
// EnhancementChain) in a child process, aie-plugin-host chain. Frames go
// both ways through one shared memory region (memfd, mapped by both);
// requests and results (the FrameEnhancement less its image) go through a
// SOCK_SEQPACKET socketpair. A plugin that crashes, aborts, exits or takes
// longer than the per-frame limit ends only the child: the frame comes back
// unenhanced and failed, with the plugin's name (found by the child's signal
// and exit handlers from the stack: the innermost frame in a plugin file)
// and the frame index; the child is started again for the next frame.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "aie/host/enhancement_chain.hpp"

namespace aie::isolation {

class IsolatedChain {
 public:
  struct Options {
    std::string mission;                    // the mission file (or shipped name) the child loads
    std::vector<std::string> plugin_paths;  // searched first, as the host's registry did
    bool strict = false;                    // a plugin failure throws PluginError naming the frame
    double frame_timeout_s = 2.0;           // the whole chain's time for one frame
    uint64_t run_id = 1;                    // the first child's; each restart gets the next
  };
  // Starts the child and builds its chain; throws PluginError with the
  // child's message when it cannot (a bad parameter, a plugin not found).
  explicit IsolatedChain(Options options);
  ~IsolatedChain();
  IsolatedChain(const IsolatedChain&) = delete;
  IsolatedChain& operator=(const IsolatedChain&) = delete;

  // As EnhancementChain::process; a plugin that ends the child or overruns
  // the limit is a failed frame (or PluginError when strict).
  aie::host::FrameEnhancement process(const cv::Mat& frame, uint64_t index, double timestamp);

  // Failures that ended the child, by plugin ("unidentified" when the child
  // died without naming one); the failures a plugin returned are not counted here.
  const std::map<std::string, int64_t>& contained_failures() const { return contained_; }
  int restarts() const { return restarts_; }
  pid_t child_pid() const { return pid_; }

 private:
  void start(size_t frame_bytes);
  void stop_child();
  std::string end_child_after_failure(bool timed_out, uint64_t index);

  Options options_;
  pid_t pid_ = -1;
  int ctrl_ = -1;        // our end of the socketpair
  int shm_fd_ = -1;
  void* shm_ = nullptr;  // header, then input and output frames
  size_t shm_size_ = 0, frame_capacity_ = 0;
  int restarts_ = 0;  // children ended by a failure
  int starts_ = 0;    // children started (each gets the next run id)
  std::map<std::string, int64_t> contained_;
};

// The chain mode of aie-plugin-host: argv after "chain" (CTRL_FD SHM_FD
// RUN_ID MISSION [PLUGIN_PATH]...). Returns the exit status.
int serve_chain(int argc, char** argv);

}  // namespace aie::isolation
