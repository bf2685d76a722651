// libFuzzer target: any bytes as the `model` file of the aquavisnet plugin
// load as a network that runs on AquaVisNet's 1x3x128x128 input and gives 4
// probabilities, or are refused with ModelError naming the file.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <opencv2/core/utils/logger.hpp>

#include "aie/aquavisnet/load_model.hpp"
#include "aie/aquavisnet/model.hpp"
#include "fuzz_common.hpp"

// AddressSanitizer holds 256 MB of freed memory back by default; OpenCV's
// importer frees and allocates so much per model that every run then faults
// in fresh pages (3.6 ms of a 4.7 ms read of a small model). OpenCV is not
// instrumented, so the quarantine catches nothing there; 16 MB still covers
// this harness's and the loader's own frees.
extern "C" const char* __asan_default_options() { return "quarantine_size_mb=16"; }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // OpenCV's log of each refused node and its worker threads cost more than
  // a small model's forward pass; neither changes what is loaded.
  static const bool quiet = [] {
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    cv::setNumThreads(1);
    return true;
  }();
  (void)quiet;
  const auto path = aie::fuzz::scratch() / "model.onnx";
  aie::fuzz::write_input(path, data, size);
  try {
    cv::dnn::Net net = aie::aquavisnet::load_checked_model(path.string());
    // A model that loaded is one: it runs again on another input of the same
    // shape and gives 4 values (the loader proved them probabilities on its
    // own probe; what other inputs give is the plugin's check at run time).
    const int shape[] = {1, aie::aquavisnet::kInputChannels, aie::aquavisnet::kInputSize,
                         aie::aquavisnet::kInputSize};
    cv::Mat probe(4, shape, CV_32F, cv::Scalar(0.25));
    net.setInput(probe);
    const cv::Mat out = net.forward();
    if (out.total() != static_cast<size_t>(aie::aquavisnet::kNumClasses) || out.depth() != CV_32F) std::abort();
  } catch (const aie::aquavisnet::ModelError& e) {
    if (std::string(e.what()).find(path.string()) == std::string::npos) std::abort();
  }
  return 0;
}
