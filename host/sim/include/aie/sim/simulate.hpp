// Writing simulated sequences (TUM-style folders) and classifier data sets.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "aie/sim/scene.hpp"
#include "aie/sim/trajectory.hpp"
#include "aie/sim/water.hpp"

namespace aie::sim {

struct SimulateOptions {
  std::string out_dir;
  std::string condition = "normal";  // a preset name or "dynamic"
  TrajectoryOptions trajectory;
  SceneOptions scene;
  std::uint64_t seed = 1;
  bool distortion = false;  // render with the paper's lens distortion (and write it to camera.yaml)
  bool write_depth = false; // depth/ as 16-bit PNG in 0.1 mm units (range along the optical axis)
  double scale = 1.0;       // image size relative to 640x480 (intrinsics scale with it)
  int png_compression = 1;  // 0-9; low is fast
  // Classifier sets: vary light, lamp and camera per frame beyond the presets
  // (aie::sim::draw_capture_variation), and let clear water carry more haze
  // (turbidity up to 0.12, still clear of the 0.175 threshold).
  bool wide_variation = false;
  // With wide_variation or a photo set: the camera's processing as well
  // (aie::sim::draw_camera_path: white balance, black pedestal).
  bool camera_path = false;
  // With camera_path: the flat black pedestal (analogue setup level, flare)
  // on half of the frames; off, a frame's lifted black is only the sensor
  // offset that a dim frame's gain raises, so a daylit frame's is at most 2%.
  bool flat_pedestal = true;
  // Sequences: the sensor noise's standard deviation times this (shot and
  // read noise alike). 1 is the presets' raw sensor at its gain; a camera
  // whose processing denoises before a video codec leaves far less (0.3
  // gives the 1.5 grey levels measured on independently rendered H.264
  // footage at the brightness of lowlight_B, whose raw sensor gives 5).
  double sensor_noise = 1.0;
};

// Progress callback: (done, total).
using Progress = std::function<void(int, int)>;

// Renders a sequence into out_dir: rgb/, rgb.txt, groundtruth.txt, labels.txt,
// conditions.txt, camera.yaml, meta.json (and depth/, depth.txt). Throws
// std::runtime_error / std::invalid_argument with a clear message.
void simulate_sequence(const SimulateOptions& options, const Progress& progress = {});

// Renders `per_class` single frames for each class into out_dir/<class>/,
// with random poses, scenes and strengths; index.csv lists every image with its
// parameters, meta.json the generator settings.
void simulate_classifier_set(const SimulateOptions& options, int per_class,
                             const Progress& progress = {});

// Real photographs seen through the simulator's water model
// (aie::sim::photo_in_water), `per_photo` frames of each class per photo with
// the classifier set's strength ranges and a capture variation each. The
// photos are split before anything is rendered: a seeded `holdout` share of
// them goes to out_dir/val/<class>/, the rest to out_dir/train/<class>/, so no
// photograph is in both. index.csv lists every frame with its photo and split.
void simulate_photo_set(const SimulateOptions& options, const std::vector<std::string>& photos, int per_photo,
                        double holdout, const Progress& progress = {});

}  // namespace aie::sim
