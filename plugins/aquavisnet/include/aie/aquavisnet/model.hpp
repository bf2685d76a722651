// AquaVisNet (paper, Section 3, Table 1): the four environment labels, the
// network's input geometry and the one preprocessing used by both training
// and inference, so the two can never drift apart.
//
// Preprocessing, in order:
//   1. resize the BGR8 frame to 128x128 with cv::INTER_AREA (pixel-area
//      averaging: no aliasing when shrinking a 640x480 frame; aspect ratio is
//      not kept, the whole frame is seen);
//   2. reorder channels to RGB (the PyTorch convention, so a model trained in
//      Python with torchvision-style loading drops in);
//   3. scale to float in [0, 1] (value / 255; no mean or std normalisation);
//   4. lay out as NCHW, 1x3x128x128.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace aie::aquavisnet {

inline constexpr int kInputSize = 128;
inline constexpr int kInputChannels = 3;
inline constexpr int kNumClasses = 4;
inline constexpr int kInputValues = kInputChannels * kInputSize * kInputSize;

// Table 1 geometry: 3x3 convolutions without padding, 2x2/2 max-pooling that
// floors (PyTorch's and ONNX's default, ceil_mode = 0):
//   128 -conv-> 126 -pool-> 63 -conv-> 61 -pool-> 30, so fc1 sees 64*30*30.
inline constexpr int kConv1Filters = 32;
inline constexpr int kConv2Filters = 64;
inline constexpr int kFc1Units = 64;
inline constexpr int pooled_size(int in, bool ceil_mode) { return ceil_mode ? (in - 2 + 1) / 2 + 1 : (in - 2) / 2 + 1; }
inline constexpr int kFeatureSide = pooled_size(pooled_size(kInputSize - 2, false) - 2, false);
inline constexpr int kFlattenSize = kConv2Filters * kFeatureSide * kFeatureSide;
static_assert(kFeatureSide == 30, "Table 1 geometry: 61 -> 30 after the second pooling");

using Probabilities = std::array<double, kNumClasses>;

// The label names, in the order of the network's outputs.
inline const std::array<std::string, kNumClasses>& labels() {
  static const std::array<std::string, kNumClasses> names = {"normal", "lowlight", "turbid", "lowlight_turbid"};
  return names;
}

// Index of a label name, or -1 when it is not one of the four.
inline int label_index(const std::string& name) {
  for (int i = 0; i < kNumClasses; ++i)
    if (labels()[i] == name) return i;
  return -1;
}

// Step 1: the network-sized BGR8 image (training caches this).
inline cv::Mat resize_for_network(const cv::Mat& bgr) {
  if (bgr.empty()) throw std::invalid_argument("aquavisnet: empty image");
  if (bgr.type() != CV_8UC3)
    throw std::invalid_argument("aquavisnet: expected an 8-bit 3-channel BGR image, got type " +
                                std::to_string(bgr.type()));
  if (bgr.rows == kInputSize && bgr.cols == kInputSize) return bgr;
  cv::Mat small;
  cv::resize(bgr, small, cv::Size(kInputSize, kInputSize), 0, 0, cv::INTER_AREA);
  return small;
}

// Steps 2-4 on a 128x128 BGR8 image: writes kInputValues floats, RGB planes.
inline void to_input_chw(const cv::Mat& small_bgr, float* chw) {
  if (small_bgr.type() != CV_8UC3 || small_bgr.rows != kInputSize || small_bgr.cols != kInputSize)
    throw std::invalid_argument("aquavisnet: to_input_chw wants a 128x128 BGR8 image");
  constexpr int plane = kInputSize * kInputSize;
  constexpr float scale = 1.0f / 255.0f;
  float* r = chw;
  float* g = chw + plane;
  float* b = chw + 2 * plane;
  for (int y = 0; y < kInputSize; ++y) {
    const uint8_t* px = small_bgr.ptr<uint8_t>(y);
    for (int x = 0; x < kInputSize; ++x, px += 3) {
      const int i = y * kInputSize + x;
      b[i] = px[0] * scale;
      g[i] = px[1] * scale;
      r[i] = px[2] * scale;
    }
  }
}

// The whole preprocessing into a 1x3x128x128 CV_32F blob (reuses `blob`).
inline void preprocess(const cv::Mat& bgr, cv::Mat& blob) {
  const int shape[] = {1, kInputChannels, kInputSize, kInputSize};
  blob.create(4, shape, CV_32F);
  to_input_chw(resize_for_network(bgr), blob.ptr<float>());
}

// Row-major 4x4 confusion matrix: rows are the true label, columns the predicted one.
struct Confusion {
  std::array<std::array<int64_t, kNumClasses>, kNumClasses> counts{};
  void add(int truth, int predicted) { ++counts.at(truth).at(predicted); }
  int64_t total() const {
    int64_t n = 0;
    for (const auto& row : counts)
      for (auto c : row) n += c;
    return n;
  }
  int64_t correct() const {
    int64_t n = 0;
    for (int i = 0; i < kNumClasses; ++i) n += counts[i][i];
    return n;
  }
  // Fraction correct; 0 for an empty matrix (never NaN).
  double accuracy() const { return total() == 0 ? 0.0 : static_cast<double>(correct()) / total(); }
};

}  // namespace aie::aquavisnet
