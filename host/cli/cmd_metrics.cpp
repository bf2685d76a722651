// aie metrics: no-reference quality metrics (UIQM and its parts, UCIQE,
// average brightness) of images, as a table or one JSON record per image.
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "aie/host/json.hpp"
#include "aie/metrics/metrics.hpp"
#include "command.hpp"
#include "common.hpp"

namespace {

int run_metrics(int argc, char** argv) {
  namespace po = aie::cli::po;
  po::options_description desc("aie metrics");
  desc.add_options()("help,h", "show this help")(
      "inputs", po::value<std::vector<std::string>>()->required(), "image files or directories")(
      "json", "one JSON record per image (path, uiqm, uicm, uism, uiconm, uciqe, brightness, contrast)")(
      "recursive", "descend into subdirectories")(
      "paper", "follow the papers' text instead of the compatible implementations "
               "(UISM lambda_b 0.114, exact trimmed mean, absolute UCIQE luminance contrast)")(
      "block", po::value<int>()->default_value(10), "UISM/UIConM block size (FUnIE 10, paper 8)");
  po::positional_options_description positional;
  positional.add("inputs", -1);
  po::variables_map vm;
  int rc = 0;
  const std::string usage = "aie metrics IMAGE|DIR... [--json] [--recursive] [--paper] [--block N]";
  if (!aie::cli::parse_command_line(argc, argv, desc, &positional, vm, usage, &rc)) return rc;

  aie::metrics::UiqmOptions uiqm_options;
  aie::metrics::UciqeOptions uciqe_options;
  uiqm_options.block_size = vm["block"].as<int>();
  if (uiqm_options.block_size < 2 || uiqm_options.block_size > 256) {
    std::cerr << "aie metrics: --block " << uiqm_options.block_size << " is outside [2, 256]\n";
    return 2;
  }
  if (vm.count("paper")) {
    uiqm_options.convention = aie::metrics::Convention::kPaper;
    uciqe_options.convention = aie::metrics::Convention::kPaper;
  }
  const bool json = vm.count("json") > 0;

  std::vector<std::string> files;
  for (const auto& in : vm["inputs"].as<std::vector<std::string>>()) {
    try {
      const auto found = aie::cli::list_image_files(in, vm.count("recursive") > 0);
      if (found.empty()) std::cerr << "aie metrics: " << in << ": no image files\n";
      files.insert(files.end(), found.begin(), found.end());
    } catch (const std::exception& e) {
      std::cerr << "aie metrics: " << e.what() << '\n';
      rc = 1;
    }
  }
  if (!json)
    std::printf("%-48s %8s %8s %8s %8s %8s %10s %8s\n", "image", "UIQM", "UICM", "UISM", "UIConM", "UCIQE",
                "brightness", "contrast");
  double sum_uiqm = 0, sum_uciqe = 0, sum_brightness = 0;
  int measured = 0;
  for (const auto& path : files) {
    const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
    if (img.empty()) {
      std::cerr << "aie metrics: " << path << ": cannot read the image\n";
      rc = 1;
      continue;
    }
    try {
      const auto q = aie::metrics::uiqm(img, uiqm_options);
      const double uciqe = aie::metrics::uciqe(img, uciqe_options);
      const double brightness = aie::metrics::average_brightness(img);
      const double contrast = aie::metrics::rms_contrast(img);
      if (json) {
        std::cout << aie::host::JsonObject()
                         .add("path", path)
                         .add("uiqm", q.uiqm)
                         .add("uicm", q.uicm)
                         .add("uism", q.uism)
                         .add("uiconm", q.uiconm)
                         .add("uciqe", uciqe)
                         .add("brightness", brightness)
                         .add("contrast", contrast)
                         .str()
                  << '\n';
      } else {
        std::printf("%-48s %8.4f %8.4f %8.4f %8.4f %8.4f %10.4f %8.4f\n", path.c_str(), q.uiqm, q.uicm, q.uism,
                    q.uiconm, uciqe, brightness, contrast);
      }
      sum_uiqm += q.uiqm;
      sum_uciqe += uciqe;
      sum_brightness += brightness;
      ++measured;
    } catch (const std::exception& e) {
      std::cerr << "aie metrics: " << path << ": " << e.what() << '\n';
      rc = 1;
    }
  }
  if (!json && measured > 1)
    std::printf("%-48s %8.4f %8s %8s %8s %8.4f %10.4f\n", ("mean of " + std::to_string(measured)).c_str(),
                sum_uiqm / measured, "", "", "", sum_uciqe / measured, sum_brightness / measured);
  if (measured == 0 && rc == 0) {
    std::cerr << "aie metrics: no images measured\n";
    rc = 1;
  }
  return rc;
}

}  // namespace

AIE_COMMAND(metrics, "image quality metrics (UIQM, UCIQE, brightness) of images or folders", run_metrics)
