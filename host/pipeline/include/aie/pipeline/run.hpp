// The host's main loop (`aie run`): for each frame of a dataset, the
// mission's enhancement chain, then the SLAM; at the end, the outputs and the
// evaluation against the dataset's ground truth when it has one.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "aie/eval/evaluate.hpp"

namespace aie::pipeline {

// Seconds of the windows of RunSummary::window_ate.
constexpr double kErrorWindowS = 5.0;

// How a run ended, as `aie run`'s exit code (the value) and metrics.json's
// "exit_status" (exit_status_name) say it; the table is in the README, the
// reasons in docs/design/0015-how-a-run-ends.md.
enum class ExitStatus : int {
  ok = 0,                  // complete and initialised
  error = 1,               // anything else: an exception in the SLAM
  usage = 2,               // the command line (aie run itself never returns it)
  bad_input = 3,           // mission, camera, dataset, a bad frame under --fail-on-bad-frame, no readable frame
  never_initialised = 4,   // every frame went through, no map was ever made
  plugin_failure = 5,      // a plugin failed under --strict, or every enhancement failed
  output_error = 6,        // an output could not be written, or --out is in use
  interrupted = 130,       // SIGINT (128 + 2, as shells report it)
  terminated = 143,        // SIGTERM (128 + 15)
};
const char* exit_status_name(ExitStatus status);  // "ok", "bad_input", ...
inline int exit_code(ExitStatus status) { return static_cast<int>(status); }

struct RunOptions {
  std::string mission = "default";  // file or shipped name
  std::string dataset;              // folder (TUM, EuRoC, images) or video file
  std::string out_dir;
  std::string camera;               // --camera; else the mission's; else the dataset's camera.yaml
  std::vector<std::string> plugin_paths;
  double image_fps = 0;             // for a plain image folder
  bool skip_bad_frames = true;      // else a missing/corrupt frame is fatal
  bool strict_plugins = false;      // a plugin failure on a frame is fatal
  // The chain runs in a child process (aie::isolation::IsolatedChain), as
  // the mission's isolation { isolate_plugins } also asks.
  bool isolate_plugins = false;
  double plugin_timeout_s = 0;      // the isolated chain's limit per frame; 0: the mission's, else 2 s
  bool deterministic = false;       // overrides the mission's slam.deterministic when set
  bool threaded_mapping = true;     // local mapping in its own thread (ignored when deterministic)
  int64_t max_frames = -1;
  bool save_enhanced = false;       // enhanced/*.png, whatever the mission's outputs { enhanced_images } says
  bool quiet = false;
  bool progress = false;            // a live progress line on stderr
  bool force = false;               // write into an --out that another run holds
  // Map files (slam/io/README.md): the atlas is written to save_map after the
  // run (also a stopped one), and the run starts in load_map's atlas,
  // relocalising against it; localize: localisation only
  // (slam::Config::localisation_only), needs load_map.
  std::string save_map;
  std::string load_map;
  bool localize = false;
  // trajectory.txt and keyframes.txt are rewritten (atomically) at most this
  // often during the run, so that a run killed outright leaves its track so
  // far; 0: after every frame.
  double checkpoint_interval_s = 1.0;
  // Set to a signal number (SIGINT, SIGTERM) to stop the run at the next
  // frame; it then writes what it has. Null: never asked.
  const std::atomic<int>* stop_signal = nullptr;
};

// A loop closed or a map merged: the keyframe that recognised the place and
// the earlier keyframe it matched, with both timestamps, so that a caller
// with ground truth can tell a true place from a look-alike
// (aie::eval::judge_same_place).
struct PlaceEvent {
  double timestamp = 0;        // of the recognising keyframe
  uint64_t keyframe_id = 0;
  uint64_t match_keyframe_id = 0;
  // Of the matched keyframe, from the final atlas. When it was culled after
  // the event, match_timestamp_exact is false and this is the nearest live
  // keyframe's by id (ids grow with time); NaN when no keyframe is left.
  double match_timestamp = 0;
  bool match_timestamp_exact = true;
  int inliers = 0, matches = 0;
  double scale = 1;
};

struct RunSummary {
  std::string metrics_json;  // what metrics.json holds
  // The frame loop reached the end of the sequence or max_frames; else
  // stop_reason says why it stopped early ("interrupted", "bad_frame", ...).
  bool completed = false;
  std::string stop_reason;
  ExitStatus status = ExitStatus::ok;
  std::string error;                       // why status is not ok, in words
  std::vector<std::string> files_written;  // in out_dir
  int frames_total = 0, frames_tracked = 0, frames_skipped = 0, enhancement_failures = 0;
  int frames_posed_after_init = 0;  // of frames_tracked: waited through by the initialiser, posed once a map existed
  double init_time_s = -1, tracking_duration_s = 0, fps = 0, peak_rss_mb = 0;
  int keyframes = 0, map_points = 0, maps = 0;
  int keyframes_loaded = 0;           // from RunOptions::load_map
  double localised_after_s = -1;      // with load_map: dataset time to the first relocalisation; -1: never
  int frames_in_largest_map = 0;  // of frames_tracked: posed in the map that holds the most frames
  // Threaded runs on recorded data: tracking waits for local mapping rather
  // than run ahead of it; the wall time it spent waiting.
  bool waits_for_local_mapping = false;
  double mapping_wait_s = 0;
  bool has_ate = false;
  aie::eval::EvalResult ate;  // of the largest map, when the dataset has ground truth
  // The largest map's error over 5 s windows, each aligned on its own
  // (eval::windowed_ate): locally right but drifting, or locally wrong.
  aie::eval::WindowedError window_ate;
  double distance_travelled_m = 0;  // along the ground truth
  // The main map's first two keyframes against the ground truth, when both
  // are known (eval::relative_motion_error): the two-view start, unless
  // keyframe culling has removed its second keyframe.
  bool has_init_error = false;
  aie::eval::MotionError init_error;
  std::map<std::string, int> labels;  // frames per classifier label
  bool plugins_isolated = false;      // the chain ran in a child process
  // Isolated: the frames whose plugin ended the child (a crash, abort, exit
  // or the time limit), by plugin ("unidentified" when none was named).
  std::map<std::string, int64_t> contained_plugin_failures;
  std::vector<std::pair<double, std::string>> frame_labels;  // (timestamp, label) per labelled frame
  std::vector<PlaceEvent> loop_events, merge_events;  // in order (metrics.json's loop_events, merge_events)
};

// A run that gives no result. status says which kind (bad_input before the
// first frame, interrupted, output_error...); when the run had started, the
// outputs were written as far as they could be and `summary` says what they
// hold (has_summary).
struct RunError : std::runtime_error {
  RunError(ExitStatus status, const std::string& message) : std::runtime_error(message), status(status) {}
  explicit RunError(const RunSummary& summary)
      : std::runtime_error(summary.error), status(summary.status), has_summary(true), summary(summary) {}
  ExitStatus status;
  bool has_summary = false;
  RunSummary summary;
};

// Throws RunError when the run has no result: refused before its first frame
// (a bad mission, dataset or camera, an output folder in use; nothing is
// written), stopped early (a stop signal, a bad frame under
// skip_bad_frames = false, a plugin failure under strict_plugins, an
// exception in the SLAM, a failed write), no frame could be read, or an
// output could not be written. Otherwise returns, and summary.status says
// whether the result is usable: a sequence that never initialises, or whose
// every enhancement failed, ends with that status and the report saying so.
RunSummary run(const RunOptions& options);

// Peak resident set size of this process, in MiB.
double peak_rss_mb();

// ASCII PLY of points.
void write_ply(const std::string& path, const std::vector<std::array<double, 3>>& points);

}  // namespace aie::pipeline
