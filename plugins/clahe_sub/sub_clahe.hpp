// SUB-CLAHE (paper section 4.1): contrast-limited adaptive histogram
// equalisation run on each of the B, G and R channels separately, with the
// clip threshold N_c = N_a + beta (u_x u_y - N_a) of equation (2) per channel
// and the clipped excess redistributed until no bin exceeds N_c.
#pragma once

#include <array>

#include <opencv2/core.hpp>

namespace aie::clahe_sub {

inline constexpr int kGrayLevels = 256;  // L_g for 8-bit channels

struct SubClaheSettings {
  std::array<double, 3> beta{0.01, 0.01, 0.01};  // B, G, R; 0 = flat histogram, 1 = plain HE
  int grid_cols = 8;                             // tiles across
  int grid_rows = 8;                             // tiles down
  // true: the paper's step (5), redistribute until no bin exceeds N_c.
  // false: a single redistribution, as cv::CLAHE and Zuiderveld do.
  bool iterate = true;
};

struct SubClaheReport {
  // N_c per channel (B, G, R) in pixels per grey level, for the average tile.
  std::array<double, 3> clip_threshold{};
  // Fraction of the channel's pixels that were clipped and redistributed.
  std::array<double, 3> clipped_fraction{};
};

// The clip threshold of equation (2) for a tile of tile_pixels pixels.
double clip_threshold(double beta, double tile_pixels);

// The integer clip limit: max(floor(N_c), ceil(N_a)), so that it can be met.
int clip_limit(int tile_pixels, double beta);

// Clips `hist` (kGrayLevels bins, summing to tile_pixels) at clip_limit() and
// redistributes the excess uniformly, repeating until no bin exceeds the
// limit. Returns the number of pixels clipped in the first pass.
int clip_and_redistribute(int* hist, int tile_pixels, double beta);
// The same with one redistribution pass (bins may end above the limit).
int clip_and_redistribute_once(int* hist, int tile_pixels, double beta);

// One 8-bit channel; tiles are ceil(size / grid) pixels and the image is
// mirrored to whole tiles for the histograms when the grid does not divide it.
void sub_clahe_channel(const cv::Mat& src, cv::Mat& dst, double beta, int grid_cols, int grid_rows,
                       bool iterate = true, double* clipped_fraction = nullptr);

// 8-bit BGR in, 8-bit BGR out (dst may not alias src). Throws
// std::invalid_argument for another type or an image with tiles under 2x2 pixels.
void sub_clahe(const cv::Mat& bgr, cv::Mat& dst, const SubClaheSettings& settings,
               SubClaheReport* report = nullptr);

}  // namespace aie::clahe_sub
