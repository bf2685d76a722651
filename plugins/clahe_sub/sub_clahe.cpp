#include "sub_clahe.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace aie::clahe_sub {
namespace {

constexpr int kWeightBits = 11;  // fixed-point bilinear weights: 1/2048 of a tile
constexpr int kWeightOne = 1 << kWeightBits;

// For each position along one axis: the two neighbouring tiles and the weight
// of the second. Tile centres sit at (i + 0.5) * tile_size in the coordinates
// OpenCV's CLAHE uses (pixel x at x), so the interpolation matches cv::CLAHE's.
struct AxisWeights {
  std::vector<int> first, second, weight;  // weight of `second` in 1/kWeightOne
};

AxisWeights axis_weights(int size, int tiles, int tile_size) {
  AxisWeights a;
  a.first.resize(size);
  a.second.resize(size);
  a.weight.resize(size);
  const double scale = 1.0 / tile_size;
  for (int x = 0; x < size; ++x) {
    const double f = x * scale - 0.5;
    const int t1 = static_cast<int>(std::floor(f));
    const double w = f - t1;
    a.first[x] = std::clamp(t1, 0, tiles - 1);
    a.second[x] = std::clamp(t1 + 1, 0, tiles - 1);
    a.weight[x] = static_cast<int>(std::lround(w * kWeightOne));
  }
  return a;
}

// out[i] = top[i] * (1 - w) + bottom[i] * w with w = w_bottom / kWeightOne,
// rounded to 1/256 of a grey level (255 * 256 fits 16 bits), exactly
// floor((top * (kWeightOne - w_bottom) + bottom * w_bottom + 4) / 8).
// Written in 16-bit lanes so that the compiler vectorises it on any target:
// with w_bottom = 8 w_hi + w_lo, the sum is top * 256 + d * w_hi + (d * w_lo + 4) / 8
// for d = bottom - top; the partial sums wrap modulo 2^16 but the total fits.
void blend_rows(const uint8_t* top, const uint8_t* bottom, int w_bottom, uint16_t* out, size_t n) {
  static_assert(kWeightBits == 11, "the split below assumes 11-bit weights");
  const uint16_t w_hi = static_cast<uint16_t>(w_bottom >> 3);
  const int16_t w_lo = static_cast<int16_t>(w_bottom & 7);
  for (size_t i = 0; i < n; ++i) {
    const int16_t d = static_cast<int16_t>(bottom[i] - top[i]);
    const int16_t fine = static_cast<int16_t>(static_cast<int16_t>(d * w_lo + 4) >> 3);
    out[i] = static_cast<uint16_t>(static_cast<uint16_t>(top[i] << 8) + static_cast<uint16_t>(d) * w_hi +
                                   static_cast<uint16_t>(fine));
  }
}

void check_input(const cv::Mat& src, int expected_type, int grid_cols, int grid_rows,
                 const char* fn) {
  if (src.empty()) throw std::invalid_argument(std::string(fn) + ": image is empty");
  if (src.type() != expected_type)
    throw std::invalid_argument(std::string(fn) + ": wants an 8-bit " +
                                (expected_type == CV_8UC3 ? "BGR" : "single-channel") +
                                " image, got " + std::to_string(src.channels()) +
                                " channel(s) of depth " + std::to_string(src.depth()));
  if (grid_cols < 1 || grid_rows < 1 || grid_cols > 256 || grid_rows > 256)
    throw std::invalid_argument(std::string(fn) + ": grid " + std::to_string(grid_cols) + "x" +
                                std::to_string(grid_rows) + " is outside [1, 256]");
  if (src.cols / grid_cols < 2 || src.rows / grid_rows < 2)
    throw std::invalid_argument(std::string(fn) + ": image " + std::to_string(src.cols) + "x" +
                                std::to_string(src.rows) + " is too small for a " +
                                std::to_string(grid_cols) + "x" + std::to_string(grid_rows) +
                                " grid (tiles need at least 2x2 pixels)");
}

void check_beta(double beta, const char* fn) {
  if (!(beta >= 0.0 && beta <= 1.0))
    throw std::invalid_argument(std::string(fn) + ": beta " + std::to_string(beta) +
                                " is outside [0, 1]");
}

// Steps (2)-(7) on a CN-channel interleaved image, channel c with beta[c].
// When the grid does not divide the image, the histograms are taken on the
// image extended by mirroring (BORDER_REFLECT_101) to whole tiles, as
// cv::CLAHE does, so that every tile has the same number of pixels.
template <int CN>
void clahe_interleaved(const cv::Mat& src, cv::Mat& dst, const double* beta, int grid_cols,
                       int grid_rows, bool iterate, double* clipped_fraction) {
  const int width = src.cols, height = src.rows;
  const int tile_w = (width + grid_cols - 1) / grid_cols, tile_h = (height + grid_rows - 1) / grid_rows;
  cv::Mat padded = src;
  if (tile_w * grid_cols != width || tile_h * grid_rows != height)
    cv::copyMakeBorder(src, padded, 0, tile_h * grid_rows - height, 0, tile_w * grid_cols - width,
                       cv::BORDER_REFLECT_101);
  const int area = tile_w * tile_h;
  // Equalisation: v -> round(255 * cdf(v) / area), as cv::CLAHE scales it.
  const float lut_scale = static_cast<float>(kGrayLevels - 1) / static_cast<float>(area);
  // luts[((ty * grid_cols + tx) * CN + c) * 256 + v]
  std::vector<uint8_t> luts(static_cast<size_t>(grid_rows) * grid_cols * CN * kGrayLevels);
  int64_t clipped[CN] = {};
  // Two histogram sets for even and odd columns: neighbouring pixels often
  // share a value, and alternating sets keeps increments of one bin apart.
  int hist2[2][CN][kGrayLevels];
  int hist[CN][kGrayLevels];
  for (int ty = 0; ty < grid_rows; ++ty) {
    for (int tx = 0; tx < grid_cols; ++tx) {
      std::fill(&hist2[0][0][0], &hist2[0][0][0] + 2 * CN * kGrayLevels, 0);
      for (int y = ty * tile_h; y < (ty + 1) * tile_h; ++y) {
        const uint8_t* p = padded.ptr<uint8_t>(y) + static_cast<size_t>(tx) * tile_w * CN;
        int x = 0;
        for (; x + 1 < tile_w; x += 2, p += 2 * CN)
          for (int c = 0; c < CN; ++c) {
            ++hist2[0][c][p[c]];
            ++hist2[1][c][p[CN + c]];
          }
        if (x < tile_w)
          for (int c = 0; c < CN; ++c) ++hist2[0][c][p[c]];
      }
      for (int c = 0; c < CN; ++c)
        for (int v = 0; v < kGrayLevels; ++v) hist[c][v] = hist2[0][c][v] + hist2[1][c][v];
      for (int c = 0; c < CN; ++c) {
        clipped[c] += iterate ? clip_and_redistribute(hist[c], area, beta[c])
                              : clip_and_redistribute_once(hist[c], area, beta[c]);
        uint8_t* lut = &luts[((static_cast<size_t>(ty) * grid_cols + tx) * CN + c) * kGrayLevels];
        int cum = 0;
        for (int v = 0; v < kGrayLevels; ++v) {
          cum += hist[c][v];
          lut[v] = cv::saturate_cast<uint8_t>(static_cast<float>(cum) * lut_scale);
        }
      }
    }
  }
  if (clipped_fraction != nullptr)
    for (int c = 0; c < CN; ++c)
      clipped_fraction[c] = static_cast<double>(clipped[c]) / (static_cast<double>(area) * grid_cols * grid_rows);

  // Step (7): bilinear interpolation between the four neighbouring tile
  // mappings, done in two passes. Per row, the top and bottom tile rows'
  // mappings are blended once into a 16-bit row mapping (vectorised, over
  // grid_cols * CN * 256 entries); per pixel, only the left and right
  // row mappings are read and blended. Half the table reads of the direct form.
  const AxisWeights wx = axis_weights(width, grid_cols, tile_w);
  const AxisWeights wy = axis_weights(height, grid_rows, tile_h);
  struct Run {  // columns that share the same pair of neighbouring tiles
    int begin, end, off_left, off_right;
  };
  std::vector<Run> runs;
  for (int x = 0; x < width;) {
    int e = x;
    while (e < width && wx.first[e] == wx.first[x] && wx.second[e] == wx.second[x]) ++e;
    runs.push_back({x, e, wx.first[x] * CN * kGrayLevels, wx.second[x] * CN * kGrayLevels});
    x = e;
  }
  dst.create(src.size(), src.type());
  const size_t lut_row = static_cast<size_t>(grid_cols) * CN * kGrayLevels;
  std::vector<uint16_t> row_lut(lut_row);
  const int* const weight_right = wx.weight.data();
  for (int y = 0; y < height; ++y) {
    const uint8_t* top = &luts[wy.first[y] * lut_row];
    const uint8_t* bottom = &luts[wy.second[y] * lut_row];
    blend_rows(top, bottom, wy.weight[y], row_lut.data(), lut_row);
    const uint16_t* rl = row_lut.data();
    const uint8_t* s = src.ptr<uint8_t>(y);
    uint8_t* d = dst.ptr<uint8_t>(y);
    for (const Run& run : runs) {
      const uint16_t* left = rl + run.off_left;
      const uint16_t* right = rl + run.off_right;
      for (int x = run.begin; x < run.end; ++x) {
        const uint32_t w_right = static_cast<uint32_t>(weight_right[x]), w_left = kWeightOne - w_right;
        for (int c = 0; c < CN; ++c) {
          const int v = s[x * CN + c] + c * kGrayLevels;
          d[x * CN + c] = static_cast<uint8_t>(
              (left[v] * w_left + right[v] * w_right + (1u << (kWeightBits + 7))) >> (kWeightBits + 8));
        }
      }
    }
  }
}

}  // namespace

double clip_threshold(double beta, double tile_pixels) {
  const double n_a = tile_pixels / kGrayLevels;  // equation (1)
  return n_a + beta * (tile_pixels - n_a);        // equation (2)
}

int clip_limit(int tile_pixels, double beta) {
  const int ceil_na = (tile_pixels + kGrayLevels - 1) / kGrayLevels;
  // The 1e-9 keeps an N_c that is a whole number in exact arithmetic from
  // flooring one below it (beta = (c - 1) / 255 for OpenCV's clipLimit c).
  return std::max(static_cast<int>(std::floor(clip_threshold(beta, tile_pixels) + 1e-9)), ceil_na);
}

int clip_and_redistribute_once(int* hist, int tile_pixels, double beta) {
  const int limit = clip_limit(tile_pixels, beta);
  int excess = 0;
  for (int v = 0; v < kGrayLevels; ++v)
    if (hist[v] > limit) {
      excess += hist[v] - limit;
      hist[v] = limit;
    }
  const int batch = excess / kGrayLevels;
  int residual = excess % kGrayLevels;
  for (int v = 0; v < kGrayLevels; ++v) hist[v] += batch;
  if (residual > 0) {
    const int step = std::max(kGrayLevels / residual, 1);
    for (int v = 0; v < kGrayLevels && residual > 0; v += step, --residual) ++hist[v];
  }
  return excess;
}

int clip_and_redistribute(int* hist, int tile_pixels, double beta) {
  // An integer limit that all tile_pixels can fit under.
  const int limit = clip_limit(tile_pixels, beta);
  int excess = 0;
  for (int v = 0; v < kGrayLevels; ++v)
    if (hist[v] > limit) {
      excess += hist[v] - limit;
      hist[v] = limit;
    }
  const int first_pass = excess;
  // Step (5): spread the excess uniformly, clip what now exceeds, repeat.
  while (excess >= kGrayLevels) {
    const int batch = excess / kGrayLevels;
    excess %= kGrayLevels;
    for (int v = 0; v < kGrayLevels; ++v) {
      hist[v] += batch;
      if (hist[v] > limit) {
        excess += hist[v] - limit;
        hist[v] = limit;
      }
    }
  }
  // Fewer pixels than grey levels remain: one each to bins with room, spread
  // evenly over the range. Total room >= excess, so this ends.
  while (excess > 0) {
    int room = 0;
    for (int v = 0; v < kGrayLevels; ++v) room += hist[v] < limit;
    const int stride = std::max(room / excess, 1);
    int seen = 0;
    for (int v = 0; v < kGrayLevels && excess > 0; ++v)
      if (hist[v] < limit && seen++ % stride == 0) {
        ++hist[v];
        --excess;
      }
  }
  return first_pass;
}

void sub_clahe_channel(const cv::Mat& src, cv::Mat& dst, double beta, int grid_cols, int grid_rows,
                       bool iterate, double* clipped_fraction) {
  check_input(src, CV_8UC1, grid_cols, grid_rows, "sub_clahe_channel");
  check_beta(beta, "sub_clahe_channel");
  if (dst.data == src.data) throw std::invalid_argument("sub_clahe_channel: dst must not alias the input");
  clahe_interleaved<1>(src, dst, &beta, grid_cols, grid_rows, iterate, clipped_fraction);
}

void sub_clahe(const cv::Mat& bgr, cv::Mat& dst, const SubClaheSettings& s, SubClaheReport* report) {
  check_input(bgr, CV_8UC3, s.grid_cols, s.grid_rows, "sub_clahe");
  for (double b : s.beta) check_beta(b, "sub_clahe");
  if (dst.data == bgr.data) throw std::invalid_argument("sub_clahe: dst must not alias the input");
  double clipped[3] = {};
  clahe_interleaved<3>(bgr, dst, s.beta.data(), s.grid_cols, s.grid_rows, s.iterate, clipped);
  if (report != nullptr) {
    const double tile = static_cast<double>((bgr.cols + s.grid_cols - 1) / s.grid_cols) *
                        ((bgr.rows + s.grid_rows - 1) / s.grid_rows);
    for (int c = 0; c < 3; ++c) {
      report->clip_threshold[c] = clip_threshold(s.beta[c], tile);
      report->clipped_fraction[c] = clipped[c];
    }
  }
}

}  // namespace aie::clahe_sub
