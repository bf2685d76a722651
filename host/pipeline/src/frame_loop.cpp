// The frame loop of a run: reader -> classifier -> assessment -> plan ->
// enhancers (the chain) -> SLAM -> frames.csv, one frame at a time.
#include <chrono>
#include <cmath>
#include <csignal>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "run_parts.hpp"

namespace aie::pipeline {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The labels and enhancement failures of the summary; the first failures
// are said on stderr.
void count_enhancement(const aie::dataset::Frame& frame, const aie::host::FrameEnhancement& enh, RunSummary& sum) {
  if (enh.failed) {
    ++sum.enhancement_failures;
    if (sum.enhancement_failures <= 5)
      std::cerr << "aie run: frame " << frame.index << " (" << frame.path << "): " << enh.error
                << "; SLAM gets it unenhanced\n";
  }
  if (!enh.label.empty()) {
    ++sum.labels[enh.label];
    sum.frame_labels.emplace_back(frame.timestamp, enh.label);
  }
}

// The enhanced frame at the size the SLAM tracks at.
cv::Mat tracking_image(const OpenedRun& run, const aie::dataset::Frame& frame, const cv::Mat& enhanced) {
  if (!run.resize) return enhanced;
  // Only frames of the calibrated size: resizing any other would hide a wrong camera file.
  if (enhanced.cols != run.source_camera.width || enhanced.rows != run.source_camera.height)
    throw std::runtime_error(frame.path + ": the frame is " + std::to_string(enhanced.cols) + "x" +
                             std::to_string(enhanced.rows) + " but " + run.camera_source + " calibrates " +
                             std::to_string(run.source_camera.width) + "x" +
                             std::to_string(run.source_camera.height));
  cv::Mat resized;
  cv::resize(enhanced, resized, cv::Size(run.camera.width, run.camera.height), 0, 0, cv::INTER_LINEAR);
  return resized;
}

// enhanced/NNNNNN.png, by frame index (which counts skipped frames too).
void save_enhanced(const OpenedRun& run, const aie::dataset::Frame& frame, const cv::Mat& enhanced) {
  std::ostringstream name;
  name << std::setw(6) << std::setfill('0') << frame.index << ".png";
  const std::string path = (run.out / "enhanced" / name.str()).string();
  std::vector<uchar> png;
  if (!cv::imencode(".png", enhanced, png)) throw OutputError(path + ": cannot encode the enhanced frame as PNG");
  write_file_atomically(path, std::string(png.begin(), png.end()));
}

// "frame 12 (seq/rgb/000012.png): " for messages about one frame.
std::string frame_context(const aie::dataset::Frame& frame) {
  return "frame " + std::to_string(frame.index) + " (" + frame.path + "): ";
}

const char* signal_reason(int signal) { return signal == SIGTERM ? "terminated" : "interrupted"; }

// The live line on stderr: frames done, fps, tracking state, label and chain, ETA.
void show_progress(int64_t done, int64_t expected, double elapsed_s, const aie::slam::TrackResult& tracked,
                   const aie::host::FrameEnhancement& enh) {
  const double fps = done / std::max(elapsed_s, 1e-9);
  std::cerr << "\rframe " << done;
  if (expected > 0) std::cerr << "/" << expected;
  std::cerr << "  " << std::setprecision(1) << std::fixed << fps << " fps  " << aie::slam::to_string(tracked.state)
            << "  " << (enh.label.empty() ? enh.chain : enh.label + " -> " + enh.chain);
  if (expected > 0) std::cerr << "  ETA " << static_cast<int>((expected - done) / std::max(fps, 1e-9)) << " s";
  std::cerr << "        " << std::flush;
}

}  // namespace

FrameLoopResult run_frame_loop(OpenedRun& run, const RunOptions& o, RunSummary& sum) {
  FrameLoopResult loop;
  const bool progress = o.progress && !o.quiet;
  const int64_t expected = static_cast<int64_t>(run.sequence->size());
  const auto t_start = Clock::now();
  auto last_checkpoint = t_start;
  auto stop = [&loop](ExitStatus status, const char* reason, const std::string& error) {
    loop.completed = false;
    loop.stop_status = status;
    loop.stop_reason = reason;
    loop.error = error;
  };
  bool progress_line_open = progress;
  aie::dataset::Frame frame;
  while (true) {
    if (o.stop_signal && o.stop_signal->load() != 0) {
      const int signal = o.stop_signal->load();
      stop(signal == SIGTERM ? ExitStatus::terminated : ExitStatus::interrupted, signal_reason(signal),
           std::string("stopped by ") + (signal == SIGTERM ? "SIGTERM" : "SIGINT") + " after " +
               std::to_string(loop.frames) + " frames");
      if (progress) std::cerr << '\n';
      progress_line_open = false;
      std::cerr << "aie run: " << loop.error << "; writing what the run has (again to quit at once)\n";
      break;
    }
    if (o.max_frames >= 0 && loop.frames >= o.max_frames) {
      loop.stop_reason = "max_frames";
      break;
    }
    try {
      if (!run.sequence->next(frame)) break;
    } catch (const std::exception& e) {
      stop(ExitStatus::bad_input, "bad_frame", e.what());
      break;
    }
    if (std::isnan(loop.first_timestamp)) loop.first_timestamp = frame.timestamp;
    loop.last_timestamp = frame.timestamp;
    aie::host::FrameEnhancement enh;
    try {
      enh = run.isolated ? run.isolated->process(frame.image, frame.index, frame.timestamp)
                         : run.chain->process(frame.image, frame.index, frame.timestamp);
    } catch (const std::exception& e) {
      stop(ExitStatus::plugin_failure, "plugin_failure", frame_context(frame) + e.what());
      break;
    }
    count_enhancement(frame, enh, sum);
    if (enh.failed || enh.plan.stages_size() > 0) ++loop.enhancement_attempts;
    const auto t0 = Clock::now();
    aie::slam::TrackResult tracked;
    try {
      aie::slam::FrameInfo info;
      info.enhanced = !enh.failed && !enh.steps.empty();
      tracked = run.slam->track(tracking_image(run, frame, enh.image), frame.timestamp, info);
    } catch (const std::exception& e) {
      stop(ExitStatus::error, "slam_error", frame_context(frame) + e.what());
      break;
    }
    const double slam_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    ++loop.frames;
    try {
      if (run.outputs.enhanced_images) save_enhanced(run, frame, enh.image);
      // The trajectory so far before the frame's row, so that a row in
      // frames.csv means its frame is in the checkpoint when the interval is 0.
      if (run.outputs.trajectory && seconds_since(last_checkpoint) >= o.checkpoint_interval_s) {
        write_trajectories(run);
        last_checkpoint = Clock::now();
      }
      if (run.frames_csv) run.frames_csv->write(frame, enh, slam_ms, tracked);
    } catch (const std::exception& e) {
      stop(ExitStatus::output_error, "output_error", e.what());
      break;
    }
    if (progress && (loop.frames % 5 == 0 || loop.frames == expected))
      show_progress(loop.frames, expected, seconds_since(t_start), tracked, enh);
  }
  if (progress_line_open) std::cerr << '\n';
  sum.plugins_isolated = run.isolated != nullptr;
  if (run.isolated) sum.contained_plugin_failures = run.isolated->contained_failures();
  // fps counts the frame loop only: the final BA after it is reported apart.
  loop.loop_s = seconds_since(t_start);
  if (progress && run.slam_config.final_ba_iterations > 0) std::cerr << "final BA over the whole map...\n";
  try {
    run.slam->shutdown();
  } catch (const std::exception& e) {
    if (loop.completed) stop(ExitStatus::error, "slam_error", std::string("the SLAM's shutdown: ") + e.what());
  }
  loop.wall_s = seconds_since(t_start);
  return loop;
}

}  // namespace aie::pipeline
