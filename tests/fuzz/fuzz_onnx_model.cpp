// libFuzzer target: any bytes as the `model` file of the aquavisnet plugin
// load as a network that runs on AquaVisNet's 1x3x128x128 input and gives 4
// probabilities, or are refused with ModelError naming the file.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "aie/aquavisnet/load_model.hpp"
#include "aie/aquavisnet/model.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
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
