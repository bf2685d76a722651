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
#include "aie/pipeline/run.hpp"
#include "aie/slam/system.hpp"

namespace aie::pipeline {

// frames.csv: one row per frame, what the chain did and what the SLAM made of it.
class FramesCsv {
 public:
  explicit FramesCsv(const std::string& path);
  void write(const aie::dataset::Frame& frame, const aie::host::FrameEnhancement& enhancement, double slam_ms,
             const aie::slam::TrackResult& tracked);

 private:
  std::ofstream file_;
};

// Everything a run holds from before its first frame to its last output.
struct OpenedRun {
  aie::host::Mission mission;
  // The chain refers to the registry: both live here, the registry first.
  std::unique_ptr<aie::host::PluginRegistry> registry;
  std::unique_ptr<aie::host::EnhancementChain> chain;
  std::unique_ptr<aie::dataset::SequenceReader> sequence;
  std::string camera_source;                 // the file the camera came from
  aie::camera::PinholeCamera source_camera;  // as calibrated, the size the frames are recorded at
  aie::camera::PinholeCamera camera;         // as the SLAM tracks (Camera.newWidth/newHeight)
  bool resize = false;                       // frames are resized from source_camera to camera
  aie::slam::Config slam_config;
  std::unique_ptr<aie::slam::System> slam;
  boost::filesystem::path out;
  std::unique_ptr<FramesCsv> frames_csv;
};

// Throws for anything that stops the run before its first frame (see run()).
std::unique_ptr<OpenedRun> open_run(const RunOptions& options);

struct FrameLoopResult {
  int64_t frames = 0;
  double first_timestamp = NAN, last_timestamp = NAN;  // NaN without frames
  double loop_s = 0;  // the frame loop alone
  double wall_s = 0;  // with the SLAM's shutdown (final BA)
};

// Every frame through the chain and the SLAM, then the SLAM's shutdown; the
// per-frame counts (labels, enhancement failures) go to summary.
FrameLoopResult run_frame_loop(OpenedRun& run, const RunOptions& options, RunSummary& summary);

// trajectory.txt, keyframes.txt, per-map trajectories, map.ply, metrics.json
// and the evaluation against the ground truth; fills the rest of summary.
void write_outputs(const OpenedRun& run, const FrameLoopResult& loop, const RunOptions& options,
                   RunSummary& summary);

}  // namespace aie::pipeline
