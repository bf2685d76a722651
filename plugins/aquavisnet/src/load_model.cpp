#include "aie/aquavisnet/load_model.hpp"

#include <cmath>

#include "aie/aquavisnet/model.hpp"

namespace aie::aquavisnet {

cv::dnn::Net load_checked_model(const std::filesystem::path& path) {
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(path.string());
  } catch (const cv::Exception& e) {
    throw ModelError("aquavisnet: '" + path.string() + "' is not a readable ONNX model: " + e.err);
  }
  if (net.empty()) throw ModelError("aquavisnet: '" + path.string() + "' holds an empty network");
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  const int shape[] = {1, kInputChannels, kInputSize, kInputSize};
  cv::Mat probe(4, shape, CV_32F, cv::Scalar(0.5));
  cv::Mat out;
  try {
    net.setInput(probe);
    out = net.forward();
  } catch (const cv::Exception& e) {
    throw ModelError("aquavisnet: '" + path.string() +
                     "' does not run on a 1x3x128x128 input (AquaVisNet's input): " + e.err);
  }
  if (out.total() != static_cast<size_t>(kNumClasses) || out.depth() != CV_32F)
    throw ModelError("aquavisnet: '" + path.string() + "' outputs " + std::to_string(out.total()) +
                     " values; AquaVisNet outputs 4 class probabilities");
  double sum = 0.0;
  for (int i = 0; i < kNumClasses; ++i) {
    const float v = out.ptr<float>()[i];
    if (!std::isfinite(v) || v < 0.0f || v > 1.0f)
      throw ModelError("aquavisnet: '" + path.string() + "' does not output probabilities (missing Softmax?)");
    sum += v;
  }
  if (std::fabs(sum - 1.0) > 1e-3)
    throw ModelError("aquavisnet: '" + path.string() + "' outputs values that do not sum to 1 (missing Softmax?)");
  return net;
}

}  // namespace aie::aquavisnet
