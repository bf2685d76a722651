// pipeline::run(): open the run, loop over its frames, write what it made.
#include "aie/pipeline/run.hpp"

#include "run_parts.hpp"

namespace aie::pipeline {

const char* exit_status_name(ExitStatus status) {
  switch (status) {
    case ExitStatus::ok: return "ok";
    case ExitStatus::error: return "error";
    case ExitStatus::usage: return "usage";
    case ExitStatus::bad_input: return "bad_input";
    case ExitStatus::never_initialised: return "never_initialised";
    case ExitStatus::plugin_failure: return "plugin_failure";
    case ExitStatus::output_error: return "output_error";
    case ExitStatus::interrupted: return "interrupted";
    case ExitStatus::terminated: return "terminated";
  }
  return "error";
}

RunSummary run(const RunOptions& options) {
  std::unique_ptr<OpenedRun> opened;
  try {
    opened = open_run(options);
  } catch (const RunError&) {
    throw;
  } catch (const std::exception& e) {
    throw RunError(ExitStatus::bad_input, e.what());
  }
  RunSummary summary;
  const FrameLoopResult loop = run_frame_loop(*opened, options, summary);
  write_outputs(*opened, loop, options, summary);
  const bool no_result = !summary.completed || summary.status == ExitStatus::output_error ||
                         (summary.status == ExitStatus::bad_input);
  if (no_result) throw RunError(summary);
  return summary;
}

}  // namespace aie::pipeline
