#include "aie/aquavisnet/load_model.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <vector>

#include "aie/aquavisnet/model.hpp"
#include "onnx_check.hpp"

namespace aie::aquavisnet {

namespace {

// Far above any Table 1 model (14.8 MB): a bigger file is something else,
// and is not read into memory.
constexpr std::uintmax_t kMaxModelBytes = std::uintmax_t{1} << 30;

std::vector<char> read_model_file(const std::filesystem::path& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw ModelError("aquavisnet: '" + path.string() + "' cannot be read: " + ec.message());
  if (size > kMaxModelBytes)
    throw ModelError("aquavisnet: '" + path.string() + "' is " + std::to_string(size) +
                     " bytes, more than any AquaVisNet model (at most 1 GiB are read)");
  std::vector<char> bytes(static_cast<size_t>(size));
  std::ifstream f(path, std::ios::binary);
  if (!f || !f.read(bytes.data(), static_cast<std::streamsize>(bytes.size())) || f.peek() != EOF)
    throw ModelError("aquavisnet: '" + path.string() + "' cannot be read (or changed while it was read)");
  return bytes;
}

}  // namespace

cv::dnn::Net load_checked_model(const std::filesystem::path& path) {
  // OpenCV's importer sees only what has AquaVisNet's shape (onnx_check.hpp),
  // from the bytes checked, not from the file read a second time.
  const std::vector<char> bytes = read_model_file(path);
  bool readable = true;
  const std::string problem =
      onnx_shape_problem(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), readable);
  if (!problem.empty())
    throw ModelError("aquavisnet: '" + path.string() +
                     (readable ? "' is not an AquaVisNet ONNX model: " : "' is not a readable ONNX model: ") + problem);
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(bytes.data(), bytes.size());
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
