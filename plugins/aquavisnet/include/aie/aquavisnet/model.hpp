// AquaVisNet (paper, Section 3, Table 1): the four environment labels, the
// network's input geometry and the one preprocessing used by both training
// and inference, so the two can never drift apart.
//
// Preprocessing, in order:
//   1. resize the BGR8 frame to 128x128 with cv::INTER_AREA (pixel-area
//      averaging: no aliasing when shrinking a 640x480 frame; aspect ratio is
//      not kept, the whole frame is seen), computed by area_resize_bgr8;
//   2. reorder channels to RGB (the PyTorch convention, so a model trained in
//      Python with torchvision-style loading drops in);
//   3. scale to float in [0, 1] (value / 255; no mean or std normalisation);
//   4. lay out as NCHW, 1x3x128x128.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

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

namespace detail {
// Pixel-area weights along one axis for shrinking `src` pixels to `dst`:
// destination pixel i covers source [i s, (i + 1) s), s = src / dst, and each
// source pixel weighs its overlap / s (the weights of one pixel sum to 1).
struct AreaTaps {
  std::vector<int> first, count;
  std::vector<float> weight;  // count.size() x stride, zero-padded
  int stride = 0;
};
inline AreaTaps area_taps(int src, int dst) {
  AreaTaps t;
  const double s = static_cast<double>(src) / dst;
  t.stride = static_cast<int>(std::ceil(s)) + 1;
  t.weight.assign(static_cast<size_t>(dst) * t.stride, 0.0f);
  for (int i = 0; i < dst; ++i) {
    const double a = i * s, b = (i + 1) * s;
    const int k0 = static_cast<int>(std::floor(a)), k1 = std::min(src, static_cast<int>(std::ceil(b)));
    t.first.push_back(k0);
    t.count.push_back(k1 - k0);
    for (int k = k0; k < k1; ++k)
      t.weight[static_cast<size_t>(i) * t.stride + (k - k0)] =
          static_cast<float>((std::min(b, k + 1.0) - std::max(a, static_cast<double>(k))) / s);
  }
  return t;
}
}  // namespace detail

// cv::INTER_AREA shrinking of a BGR8 image, done as two separable passes
// (rows, then columns) with precomputed weights: the same pixel-area average,
// in about a third of OpenCV 4.6's CPU time for 640x480 -> 128x128, whose
// scale (5 x 3.75) is not an integer and takes OpenCV's generic area path.
// Bit-identical to cv::resize(INTER_AREA) for 640x480, 320x240 and 400x300
// (test AquaVisNetModel.AreaResizeIsOpenCvsInterArea); for other sizes a few
// values may differ by one grey level (float summation order). Integer
// factors in both axes and enlargement are left to cv::resize, which has a
// fast exact path for the first and uses bilinear for the second.
inline void area_resize_bgr8(const cv::Mat& src, cv::Mat& dst, int width, int height) {
  const bool integer_factors = src.cols % width == 0 && src.rows % height == 0;
  if (integer_factors || src.cols < width || src.rows < height) {
    cv::resize(src, dst, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    return;
  }
  const detail::AreaTaps ty = detail::area_taps(src.rows, height), tx = detail::area_taps(src.cols, width);
  const int row_values = src.cols * 3;
  std::vector<float> acc(static_cast<size_t>(row_values));
  dst.create(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    // Vertical pass: a weighted sum of the source rows this output row covers.
    std::fill(acc.begin(), acc.end(), 0.0f);
    for (int j = 0; j < ty.count[y]; ++j) {
      const float w = ty.weight[static_cast<size_t>(y) * ty.stride + j];
      const uint8_t* s = src.ptr<uint8_t>(ty.first[y] + j);
      float* a = acc.data();
      for (int i = 0; i < row_values; ++i) a[i] += w * s[i];
    }
    // Horizontal pass over that row.
    uint8_t* d = dst.ptr<uint8_t>(y);
    for (int x = 0; x < width; ++x) {
      const float* a = acc.data() + 3 * tx.first[x];
      const float* w = tx.weight.data() + static_cast<size_t>(x) * tx.stride;
      float b = 0, g = 0, r = 0;
      for (int j = 0; j < tx.count[x]; ++j) {
        b += w[j] * a[3 * j];
        g += w[j] * a[3 * j + 1];
        r += w[j] * a[3 * j + 2];
      }
      d[3 * x] = cv::saturate_cast<uint8_t>(b);
      d[3 * x + 1] = cv::saturate_cast<uint8_t>(g);
      d[3 * x + 2] = cv::saturate_cast<uint8_t>(r);
    }
  }
}

// Step 1: the network-sized BGR8 image (training caches this).
inline cv::Mat resize_for_network(const cv::Mat& bgr) {
  if (bgr.empty()) throw std::invalid_argument("aquavisnet: empty image");
  if (bgr.type() != CV_8UC3)
    throw std::invalid_argument("aquavisnet: expected an 8-bit 3-channel BGR image, got type " +
                                std::to_string(bgr.type()));
  if (bgr.rows == kInputSize && bgr.cols == kInputSize) return bgr;
  cv::Mat small;
  area_resize_bgr8(bgr, small, kInputSize, kInputSize);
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
