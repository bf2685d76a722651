// Writing simulated sequences (TUM-style folders) and classifier data sets.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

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

}  // namespace aie::sim
