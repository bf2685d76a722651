// pipeline::run(): open the run, loop over its frames, write what it made.
#include "aie/pipeline/run.hpp"

#include "run_parts.hpp"

namespace aie::pipeline {

RunSummary run(const RunOptions& options) {
  RunSummary summary;
  const auto opened = open_run(options);
  const FrameLoopResult loop = run_frame_loop(*opened, options, summary);
  write_outputs(*opened, loop, options, summary);
  return summary;
}

}  // namespace aie::pipeline
