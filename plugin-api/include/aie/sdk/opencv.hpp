// Zero-copy bridges between aie_image views and cv::Mat, for plugins and
// hosts that use OpenCV. The Mat borrows the view's memory: it must not
// outlive it, and must not be reallocated (check with data pointer equality).
#pragma once

#include <opencv2/core.hpp>

#include "aie/plugin_api.h"
#include "aie/sdk/plugin.hpp"

namespace aie::sdk {

inline int cv_type_of(aie_pixel_format f) {
  switch (f) {
    case AIE_PIXEL_GRAY8: return CV_8UC1;
    case AIE_PIXEL_BGR8: return CV_8UC3;
    case AIE_PIXEL_BGRA8: return CV_8UC4;
    case AIE_PIXEL_GRAY16: return CV_16UC1;
  }
  throw ImageError("unknown pixel format");
}

inline cv::Mat as_mat(const aie_image& img) {
  return cv::Mat(img.height, img.width, cv_type_of(img.format), img.data, img.stride);
}

// A view of a Mat (8UC1, 8UC3, 8UC4 or 16UC1). The Mat keeps ownership.
inline aie_image as_view(const cv::Mat& m) {
  aie_image v{};
  v.width = m.cols;
  v.height = m.rows;
  v.stride = m.step[0];
  v.channels = m.channels();
  v.data = const_cast<uint8_t*>(m.data);
  switch (m.type()) {
    case CV_8UC1: v.format = AIE_PIXEL_GRAY8; break;
    case CV_8UC3: v.format = AIE_PIXEL_BGR8; break;
    case CV_8UC4: v.format = AIE_PIXEL_BGRA8; break;
    case CV_16UC1: v.format = AIE_PIXEL_GRAY16; break;
    default: throw ImageError("image type not representable as an aie_image (" + std::to_string(m.type()) + ")");
  }
  return v;
}

}  // namespace aie::sdk
