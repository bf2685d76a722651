// Loading a user's AquaVisNet model as the plugin does, and proving it is
// one: the plugin and the fuzz target of its loader share this code.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

#include <opencv2/dnn.hpp>

namespace aie::aquavisnet {

// A model file refused; the message names the file and what is wrong.
struct ModelError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads the ONNX model at `path` with OpenCV's DNN module (CPU, OpenCV
// backend) and proves it is an AquaVisNet: it runs on a 1x3x128x128 input
// and gives 4 probabilities that sum to 1. Throws ModelError otherwise.
cv::dnn::Net load_checked_model(const std::filesystem::path& path);

}  // namespace aie::aquavisnet
