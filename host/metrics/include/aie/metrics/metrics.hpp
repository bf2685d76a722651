// No-reference image quality metrics for underwater images.
//
// All functions take 8-bit BGR images (average_brightness also 8-bit gray)
// and throw std::invalid_argument, naming the function and the problem, for
// an empty, wrong-type or too-small image. They never return NaN.
//
// The defaults reproduce the implementations that give the value ranges of
// the paper's Tables 2-3 (see host/metrics/README.md):
//   UIQM  - FUnIE-GAN's uqim_utils.py (10x10 blocks, lambda_b = 0.144, ...)
//   UCIQE - JOU-UIP's UCIQE.py (OpenCV 8-bit Lab / 255, ...)
// and each deliberate deviation of those codes from the papers' text can be
// switched to the paper's reading through the options.
//
// Thread-safe: UISM and UCIQE keep their frame-sized scratch buffers per
// thread (thread_local), so repeated calls allocate nothing large.
#pragma once

#include <opencv2/core.hpp>

namespace aie::metrics {

// Average brightness as the paper grades low light: the mean luma
// Y = 0.299 R + 0.587 G + 0.114 B (gray: the gray value) over all pixels,
// divided by 255 and multiplied by the brightness scaling factor 4, so that a
// mid-gray frame (Y = 127.5) scores 2.0 (the paper's normal scene, 2.0026)
// and Y ~ 12.5 scores 0.2 (its darkest scene, 0.1966). Range [0, 4].
inline constexpr double kBrightnessScale = 4.0;
double average_brightness(const cv::Mat& bgr_or_gray);

// RMS contrast: the standard deviation of the luma Y (as average_brightness;
// gray: the gray value) over its mean, 0 for a black frame. Scattered light
// adds the same veil B (1 - t) to every pixel, I = J t + B (1 - t), so the
// contrast falls with the transmission t whatever the scene's brightness:
// the fusion plugin reads a daylit frame with high contrast as unveiled
// (plugins/fusion/README.md, "When the plan is lighter than the label").
double rms_contrast(const cv::Mat& bgr_or_gray);

// Block contrast: the median, over the non-overlapping 32x32 blocks that tile
// the frame from its top-left corner (pixels past the last whole block are
// ignored), of each block's population standard deviation of the luma over
// its mean (the luma as rms_contrast's); blocks whose mean is under one grey
// level are skipped, and a frame with none left gives 0. Of two middle
// values the lower is taken. A veil I = J t + B (1 - t) divides each block's
// std by 1/t and lifts its mean, so it falls with the transmission; a
// camera's black pedestal only lifts the mean. Unlike rms_contrast it does not
// read the large-scale shape of a lamp's spot, so the fusion plugin can read it
// on a dark frame (plugins/fusion/README.md). Throws for a frame under 32x32.
inline constexpr int kBlockContrastSide = 32;
double block_contrast(const cv::Mat& bgr_or_gray);

// Noise sigma of the luma in grey levels: Immerkaer's fast noise variance
// estimate (1996), sqrt(pi/2) / (6 (W-2) (H-2)) times the sum of |L * N| over
// the interior, N = [1 -2 1; -2 4 -2; 1 -2 1] the difference of two
// Laplacians, which cancels a locally planar image and keeps white noise.
// The luma is OpenCV's 8-bit grey (BGR2GRAY; gray: the gray value). The
// fusion plugin reads a dark frame with little noise as one that equalising
// would not help (plugins/fusion/README.md). Texture and edges add to it, so
// it is an upper bound of the sensor's noise; 0 for a flat frame.
double noise_sigma(const cv::Mat& bgr_or_gray);

// Which reading of a metric to follow where implementations and the paper differ.
enum class Convention {
  kCompatible,  // the widely used implementation (default; matches reference values)
  kPaper,       // the paper's text
};

struct UiqmOptions {
  // Side of the square blocks of EME (UISM) and logAMEE (UIConM). FUnIE uses 10,
  // the paper's text 8. Pixels beyond the last whole block are ignored.
  int block_size = 10;
  // kCompatible: lambda_blue = 0.144 (FUnIE's typo) and the trimmed mean skips one
  // extra low sample, as FUnIE does. kPaper: lambda_blue = 0.114 and the exact
  // alpha-trimmed mean of the paper's equation.
  Convention convention = Convention::kCompatible;
};

struct Uiqm {
  double uicm;    // colourfulness
  double uism;    // sharpness
  double uiconm;  // contrast
  double uiqm;    // 0.0282 UICM + 0.2953 UISM + 3.5753 UIConM
};

struct UciqeOptions {
  // kCompatible: con_l as JOU-UIP computes it, from a 65536-bin histogram over
  // the image's own luminance range, i.e. (L99 - L1) / (Lmax - Lmin).
  // kPaper: the absolute luminance contrast (L99 - L1) / 255.
  Convention convention = Convention::kCompatible;
};

double uicm(const cv::Mat& bgr, const UiqmOptions& options = {});
double uism(const cv::Mat& bgr, const UiqmOptions& options = {});
double uiconm(const cv::Mat& bgr, const UiqmOptions& options = {});
Uiqm uiqm(const cv::Mat& bgr, const UiqmOptions& options = {});
double uciqe(const cv::Mat& bgr, const UciqeOptions& options = {});

struct ImageQuality {
  double brightness, uicm, uism, uiconm, uiqm, uciqe;
};
// All of the above with default options.
ImageQuality measure(const cv::Mat& bgr);

// Smallest side (pixels) any metric but average_brightness accepts.
inline constexpr int kMinImageSide = 8;

}  // namespace aie::metrics
