// aie classify: label images with a classifier plugin (host/classify).
#include <algorithm>
#include <chrono>
#include <iomanip>
#include <iostream>

#include "aie/classify/classify.hpp"
#include "aie/host/plugin_instance.hpp"
#include "command.hpp"
#include "common.hpp"

namespace {

int run_classify(int argc, char** argv) {
  namespace po = aie::cli::po;
  po::options_description desc("aie classify");
  desc.add_options()("help,h", "show this help")(
      "input", po::value<std::string>()->required(),
      "an image file, a folder of images, or a folder of class subfolders (then accuracy is reported)")(
      "model", po::value<std::string>(), "ONNX model for the plugin's 'model' parameter (default: the shipped one)")(
      "plugin", po::value<std::string>()->default_value("aquavisnet"), "classifier plugin")(
      "param", po::value<std::vector<std::string>>()->composing(), "name=value for the plugin (repeatable)")(
      "recursive", "descend into subfolders (implied for a folder of class subfolders)")(
      "json", "one JSON record per image ({path, label, probabilities[, truth]}), then one summary record")(
      "quiet,q", "no progress line");
  aie::cli::add_plugin_options(desc);
  po::variables_map vm;
  int rc = 0;
  const std::string usage = "aie classify --input FILE|DIR [--model M.onnx] [--json]";
  if (!aie::cli::parse_command_line(argc, argv, desc, nullptr, vm, usage, &rc)) return rc;

  try {
    const auto registry = aie::cli::make_registry(vm);
    const auto lib = registry.get(vm["plugin"].as<std::string>(), AIE_KIND_CLASSIFIER, "classify");
    aie::v1::ParamSet overrides;
    if (vm.count("param"))
      for (const auto& a : vm["param"].as<std::vector<std::string>>())
        *overrides.add_params() = aie::cli::parse_param_assignment(a);
    const auto params = aie::classify::independent_image_params(
        lib->descriptor(), vm.count("model") ? vm["model"].as<std::string>() : "", overrides);
    const auto images = aie::classify::find_images(vm["input"].as<std::string>(), vm.count("recursive") > 0);
    const bool json = vm.count("json") > 0;
    const bool progress = !vm.count("quiet") && aie::cli::stderr_is_terminal();

    // The instance is made once: loading the model costs more than a frame.
    aie::host::Classifier classifier(lib, params);
    const auto t_start = std::chrono::steady_clock::now();
    const auto report = aie::classify::classify_images(
        images, [&](const cv::Mat& img) { return classifier.classify(img); },
        [&](const aie::classify::ImageResult& r, size_t done, size_t total) {
          if (!r.read) {
            std::cerr << "aie classify: " << r.path << ": cannot read image (missing or corrupt); skipped\n";
            if (json) std::cout << aie::classify::image_json(r) << '\n';
            return;
          }
          std::cout << (json ? aie::classify::image_json(r) : aie::classify::image_line(r)) << '\n';
          if (progress) {
            const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
            const double fps = done / std::max(s, 1e-9);
            std::cerr << "\r" << done << "/" << total << " images, " << std::fixed << std::setprecision(1) << fps
                      << " img/s, ETA " << static_cast<int>((total - done) / std::max(fps, 1e-9)) << " s   "
                      << std::flush;
          }
        });
    if (progress) std::cerr << '\n';
    if (json)
      std::cout << aie::classify::summary_json(report) << '\n';
    else
      std::cout << aie::classify::summary_text(report);
    if (report.unreadable) {
      std::cerr << "aie classify: " << report.unreadable << " of " << report.images << " images could not be read\n";
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "aie classify: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

AIE_COMMAND(classify, "label images normal/lowlight/turbid/lowlight_turbid with AquaVisNet (accuracy for class folders)",
            run_classify)
