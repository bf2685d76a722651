// The host's main loop (`aie run`): for each frame of a dataset, the
// mission's enhancement chain, then the SLAM; at the end, the outputs and the
// evaluation against the dataset's ground truth when it has one.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "aie/eval/evaluate.hpp"

namespace aie::pipeline {

// Seconds of the windows of RunSummary::window_ate.
constexpr double kErrorWindowS = 5.0;

struct RunOptions {
  std::string mission = "default";  // file or shipped name
  std::string dataset;              // folder (TUM, EuRoC, images) or video file
  std::string out_dir;
  std::string camera;               // --camera; else the mission's; else the dataset's camera.yaml
  std::vector<std::string> plugin_paths;
  double image_fps = 0;             // for a plain image folder
  bool skip_bad_frames = true;      // else a missing/corrupt frame is fatal
  bool strict_plugins = false;      // a plugin failure on a frame is fatal
  bool deterministic = false;       // overrides the mission's slam.deterministic when set
  bool threaded_mapping = true;     // local mapping in its own thread (ignored when deterministic)
  int64_t max_frames = -1;
  bool save_enhanced = false;       // enhanced/*.png
  bool quiet = false;
  bool progress = false;            // a live progress line on stderr
};

struct RunSummary {
  std::string metrics_json;  // what metrics.json holds
  int frames_total = 0, frames_tracked = 0, frames_skipped = 0, enhancement_failures = 0;
  int frames_posed_after_init = 0;  // of frames_tracked: waited through by the initialiser, posed once a map existed
  double init_time_s = -1, tracking_duration_s = 0, fps = 0, peak_rss_mb = 0;
  int keyframes = 0, map_points = 0, maps = 0;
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
  std::vector<std::pair<double, std::string>> frame_labels;  // (timestamp, label) per labelled frame
};

// Throws std::runtime_error (or MissionError / PluginError) for anything that
// stops the run before it starts: a bad mission, a missing dataset or camera.
// A sequence that never initialises ends normally, with the report saying so.
RunSummary run(const RunOptions& options);

// Peak resident set size of this process, in MiB.
double peak_rss_mb();

// ASCII PLY of points.
void write_ply(const std::string& path, const std::vector<std::array<double, 3>>& points);

}  // namespace aie::pipeline
