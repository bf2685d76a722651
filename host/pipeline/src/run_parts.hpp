// The three parts of pipeline::run(), private to aie_pipeline: opening a run
// (mission, plugins, dataset, camera, SLAM, output folder), the frame loop,
// and the outputs written once the loop has ended.
#pragma once

#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>

#include <boost/filesystem/path.hpp>

#include "aie/camera/pinhole_camera.hpp"
#include "aie/dataset/sequence.hpp"
#include "aie/host/enhancement_chain.hpp"
#include "aie/host/mission.hpp"
#include "aie/host/plugin_registry.hpp"
#include "aie/isolation/isolated_chain.hpp"
#include "aie/pipeline/run.hpp"
#include "aie/slam/system.hpp"
#include "output_files.hpp"

namespace aie::pipeline {

// frames.csv: one row per frame, what the chain did and what the SLAM made of
// it, appended as the run goes (AppendedFile). Throws OutputError.
class FramesCsv {
 public:
  explicit FramesCsv(const std::string& path);
  void write(const aie::dataset::Frame& frame, const aie::host::FrameEnhancement& enhancement, double slam_ms,
             const aie::slam::TrackResult& tracked);
  void close() { file_.close(); }

 private:
  AppendedFile file_;
};

// The files the mission's outputs { } asks for (each on unless set false;
// enhanced_images off unless set, or --save-enhanced). metrics.json is
// always written: it says how the run ended.
struct OutputSelection {
  bool trajectory = true;  // trajectory.txt, keyframes.txt, trajectory_mapN.txt
  bool map = true;         // map.ply
  bool frames_csv = true;
  bool enhanced_images = false;  // enhanced/NNNNNN.png
};

// Everything a run holds from before its first frame to its last output.
struct OpenedRun {
  // Declared first, so that the output folder stays locked until the rest is gone.
  std::unique_ptr<OutputFolderLock> lock;
  aie::host::Mission mission;
  // The chain refers to the registry: both live here, the registry first.
  std::unique_ptr<aie::host::PluginRegistry> registry;
  std::unique_ptr<aie::host::EnhancementChain> chain;  // in process, unless isolated is set
  std::unique_ptr<aie::isolation::IsolatedChain> isolated;
  std::unique_ptr<aie::dataset::SequenceReader> sequence;
  std::string camera_source;                 // the file the camera came from
  aie::camera::PinholeCamera source_camera;  // as calibrated, the size the frames are recorded at
  aie::camera::PinholeCamera camera;         // as the SLAM tracks (Camera.newWidth/newHeight)
  bool resize = false;                       // frames are resized from source_camera to camera
  aie::slam::Config slam_config;
  std::unique_ptr<aie::slam::System> slam;
  boost::filesystem::path out;
  OutputSelection outputs;
  std::unique_ptr<FramesCsv> frames_csv;  // null when outputs.frames_csv is off
};

// Throws for anything that stops the run before its first frame (see run()):
// RunError(output_error) for the output folder, anything else for the input.
std::unique_ptr<OpenedRun> open_run(const RunOptions& options);

struct FrameLoopResult {
  int64_t frames = 0;                // through the chain and the SLAM
  int64_t enhancement_attempts = 0;  // frames whose plan ran an enhancer (or failed trying)
  double first_timestamp = NAN, last_timestamp = NAN;  // NaN without frames
  double loop_s = 0;  // the frame loop alone
  double wall_s = 0;  // with the SLAM's shutdown (final BA)
  // Why the loop ended: "end_of_sequence" or "max_frames" (completed), else
  // what stopped it, with the exit status and the message that go with it.
  bool completed = true;
  std::string stop_reason = "end_of_sequence";
  ExitStatus stop_status = ExitStatus::ok;
  std::string error;
};

// trajectory.txt and keyframes.txt (and trajectory_mapN.txt with several
// maps) from the SLAM's poses now; throws OutputError.
void write_trajectories(const OpenedRun& run);

// Every frame through the chain and the SLAM, then the SLAM's shutdown; the
// per-frame counts (labels, enhancement failures) go to summary. Never
// throws for what a frame does: a stop is said in the result.
FrameLoopResult run_frame_loop(OpenedRun& run, const RunOptions& options, RunSummary& summary);

// trajectory.txt, keyframes.txt, per-map trajectories, map.ply, metrics.json
// and the evaluation against the ground truth, each that the mission asks
// for and each attempted even when another fails; fills the rest of summary,
// its status included. Never throws.
void write_outputs(OpenedRun& run, const FrameLoopResult& loop, const RunOptions& options, RunSummary& summary);

}  // namespace aie::pipeline
