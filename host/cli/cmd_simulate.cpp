// aie simulate: renders an underwater pool sequence with exact ground truth
// (TUM-style folder), or a labelled classifier data set (--classifier-set N).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <boost/program_options.hpp>

#include "aie/dataset/sequence.hpp"
#include "aie/sim/simulate.hpp"
#include "command.hpp"

namespace {

namespace po = boost::program_options;

// A one-line progress report on stderr: done/total, frames per second, ETA.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled), start_(std::chrono::steady_clock::now()) {}
  void operator()(int done, int total) {
    if (!enabled_) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double fps = elapsed > 0 ? done / elapsed : 0.0;
    const double eta = fps > 0 ? (total - done) / fps : 0.0;
    std::fprintf(stderr, "\r  frame %d/%d  %.1f frames/s  ETA %.0f s   ", done, total, fps, eta);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
};

int run_simulate(int argc, char** argv) {
  aie::sim::SimulateOptions o;
  int classifier_set = 0, per_photo = 0;
  double holdout = 0.25;
  std::vector<std::string> photo_dirs;
  std::uint64_t seed = 1;
  po::options_description desc(
      "aie simulate --out DIR [--trajectory loop|lawnmower|figure8] [--condition C] [--frames N] [--seed S]\n"
      "aie simulate --out DIR --classifier-set N [--scale F] [--seed S] [--wide-variation]\n"
      "aie simulate --out DIR --photos DIR... --per-photo K [--holdout F] [--seed S]\n\n"
      "Renders the 3.0 x 2.0 x 1.5 m test pool with coral-like relief through the paper's camera\n"
      "(640x480, 20 fps) and the underwater image formation model. Conditions: normal, lowlight_A,\n"
      "lowlight_B, lowlight_C, turbid_A, turbid_B, turbid_C, lowlight_turbid, dynamic.\n\nOptions");
  desc.add_options()("help,h", "show this help")(
      "out,o", po::value<std::string>(&o.out_dir), "output folder (created)")(
      "trajectory,t", po::value<std::string>(&o.trajectory.shape)->default_value("loop"),
      "loop | lawnmower | figure8")(
      "condition,c", po::value<std::string>(&o.condition)->default_value("normal"), "condition preset or dynamic")(
      "frames,n", po::value<int>(&o.trajectory.frames)->default_value(400), "number of frames")(
      "seed,s", po::value<std::uint64_t>(&seed)->default_value(1), "random seed (scene, motion, noise)")(
      "fps", po::value<double>(&o.trajectory.fps)->default_value(20.0, "20"), "frame rate")(
      "speed", po::value<double>(&o.trajectory.speed)->default_value(0.2, "0.2"), "mean speed, m/s")(
      "altitude", po::value<double>(&o.trajectory.altitude)->default_value(0.8, "0.8"),
      "camera height above the floor's base plane, m")(
      "tilt", po::value<double>(&o.trajectory.tilt_deg)->default_value(30.0, "30"),
      "optical axis tilt from straight down towards the heading, degrees")(
      "distortion", "render with the paper's lens distortion (written to camera.yaml)")(
      "texture", po::value<std::string>(&o.scene.texture_image), "photo draped over the floor instead of the procedural texture")(
      "depth", "also write depth/ (16-bit PNG, 0.1 mm) and depth.txt")(
      "scale", po::value<double>(&o.scale)->default_value(1.0, "1"), "image size relative to 640x480")(
      "png-compression", po::value<int>(&o.png_compression)->default_value(1), "PNG compression 0-9")(
      "sensor-noise", po::value<double>(&o.sensor_noise)->default_value(1.0, "1"),
      "sequences: the sensor noise times this, 0-4 (0.3: a camera that denoises before its video codec)")(
      "classifier-set", po::value<int>(&classifier_set),
      "write N single frames per class into normal/ lowlight/ turbid/ lowlight_turbid/")(
      "wide-variation", "classifier set: vary light, lamp and camera per frame (sets that carry over)")(
      "camera-path", "with --wide-variation or --photos: also the camera's white balance and black pedestal")(
      "no-flat-pedestal", "with --camera-path: no flat black pedestal, only the sensor offset a dim frame's gain raises")(
      "photos", po::value<std::vector<std::string>>(&photo_dirs)->multitoken(),
      "real photographs (files or folders) seen through the water model, K frames per class each")(
      "per-photo", po::value<int>(&per_photo)->default_value(0), "frames per class per photograph")(
      "holdout", po::value<double>(&holdout)->default_value(0.25, "0.25"),
      "share of the photographs held out into val/ (the rest in train/)")(
      "quiet,q", "no progress output");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, desc), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "aie simulate: " << e.what() << "\n(see aie simulate --help)\n";
    return 2;
  }
  if (vm.count("help")) {
    std::cout << desc << '\n';
    return 0;
  }
  if (o.out_dir.empty()) {
    std::cerr << "aie simulate: --out DIR is required\n";
    return 2;
  }
  if (o.png_compression < 0 || o.png_compression > 9) {
    std::cerr << "aie simulate: --png-compression must be in 0..9\n";
    return 2;
  }
  if (vm.count("classifier-set") && classifier_set < 1) {
    std::cerr << "aie simulate: --classifier-set needs N >= 1\n";
    return 2;
  }
  if (!photo_dirs.empty() && per_photo < 1) {
    std::cerr << "aie simulate: --photos needs --per-photo K >= 1\n";
    return 2;
  }
  o.wide_variation = vm.count("wide-variation") > 0;
  o.camera_path = vm.count("camera-path") > 0;
  o.flat_pedestal = vm.count("no-flat-pedestal") == 0;
  if (!o.flat_pedestal && !o.camera_path) {
    std::cerr << "aie simulate: --no-flat-pedestal changes --camera-path; give both\n";
    return 2;
  }
  o.seed = seed;
  o.distortion = vm.count("distortion") > 0;
  o.write_depth = vm.count("depth") > 0;
  const bool quiet = vm.count("quiet") > 0;
  ProgressLine progress(!quiet && isatty(STDERR_FILENO));
  const auto start = std::chrono::steady_clock::now();
  int photo_count = 0;
  try {
    if (!photo_dirs.empty()) {
      std::vector<std::string> photos;
      for (const auto& d : photo_dirs)
        for (const auto& f : aie::dataset::list_image_files(d, true)) photos.push_back(f);
      photo_count = static_cast<int>(photos.size()) * 4 * per_photo;
      aie::sim::simulate_photo_set(o, photos, per_photo, holdout, std::ref(progress));
    } else if (classifier_set > 0) {
      aie::sim::simulate_classifier_set(o, classifier_set, std::ref(progress));
    } else {
      aie::sim::simulate_sequence(o, std::ref(progress));
    }
  } catch (const std::invalid_argument& e) {
    std::cerr << "aie simulate: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "aie simulate: " << e.what() << '\n';
    return 1;
  }
  if (!quiet) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const int n = photo_count > 0 ? photo_count : classifier_set > 0 ? 4 * classifier_set : o.trajectory.frames;
    std::fprintf(stderr, "aie simulate: wrote %d images to %s in %.1f s (%.1f images/s)\n", n,
                 o.out_dir.c_str(), s, n / s);
  }
  return 0;
}

}  // namespace

AIE_COMMAND(simulate, "render an underwater pool sequence with ground truth (or a classifier set)", run_simulate)
