#include "aie/metrics/metrics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace aie::metrics {
namespace {

std::string describe_type(const cv::Mat& m) {
  return std::to_string(m.channels()) + "-channel, depth " + std::to_string(m.depth()) +
         " (CV_8U is 0)";
}

void require_bgr8(const cv::Mat& img, const char* fn, int min_side) {
  if (img.empty()) throw std::invalid_argument(std::string(fn) + ": image is empty");
  if (img.type() != CV_8UC3)
    throw std::invalid_argument(std::string(fn) + ": wants an 8-bit 3-channel BGR image, got " +
                                describe_type(img));
  if (img.rows < min_side || img.cols < min_side)
    throw std::invalid_argument(std::string(fn) + ": image is " + std::to_string(img.cols) + "x" +
                                std::to_string(img.rows) + ", needs at least " +
                                std::to_string(min_side) + "x" + std::to_string(min_side));
}

void require_block_size(const UiqmOptions& o, const char* fn) {
  if (o.block_size < 2 || o.block_size > 256)
    throw std::invalid_argument(std::string(fn) + ": block_size " + std::to_string(o.block_size) +
                                " is outside [2, 256]");
}

int min_side_for(const UiqmOptions& o) { return std::max(kMinImageSide, o.block_size); }

// Mean of the sorted samples [begin, end) of a histogram whose bin i holds the
// value value_of(i); `weight` is the caller's normaliser (FUnIE divides by
// K - T_L - T_R whatever the range length).
template <class ValueOf>
double sorted_range_sum(const std::vector<int64_t>& hist, int64_t begin, int64_t end,
                        ValueOf value_of) {
  double sum = 0.0;
  int64_t seen = 0;
  for (size_t i = 0; i < hist.size() && seen < end; ++i) {
    const int64_t lo = seen, hi = seen + hist[i];
    const int64_t take = std::min(hi, end) - std::max(lo, begin);
    if (take > 0) sum += static_cast<double>(take) * value_of(i);
    seen = hi;
  }
  return sum;
}

// Asymmetric alpha-trimmed mean and the spread about it over all samples.
struct TrimmedStats {
  double mean, variance;
};

template <class ValueOf>
TrimmedStats trimmed_stats(const std::vector<int64_t>& hist, int64_t count, ValueOf value_of,
                           Convention conv) {
  const double alpha = 0.1;
  const auto t_low = static_cast<int64_t>(std::ceil(alpha * static_cast<double>(count)));
  const auto t_high = static_cast<int64_t>(std::floor(alpha * static_cast<double>(count)));
  const int64_t kept = count - t_low - t_high;
  TrimmedStats s{0.0, 0.0};
  if (kept <= 0) return s;
  // FUnIE sums sorted[T_L+1 : K-T_R]; the paper sums the samples T_L+1..K-T_R
  // counted from 1, i.e. sorted[T_L : K-T_R].
  const int64_t begin = conv == Convention::kCompatible ? t_low + 1 : t_low;
  s.mean = sorted_range_sum(hist, begin, count - t_high, value_of) / static_cast<double>(kept);
  double sq = 0.0;
  for (size_t i = 0; i < hist.size(); ++i)
    if (hist[i] != 0) {
      const double d = value_of(i) - s.mean;
      sq += static_cast<double>(hist[i]) * d * d;
    }
  s.variance = sq / static_cast<double>(count);
  return s;
}

double uicm_unchecked(const cv::Mat& bgr, const UiqmOptions& o) {
  // RG = R - G takes 511 integer values, 2*YB = R + G - 2B takes 1021: exact
  // histograms replace the sort of the reference code.
  std::vector<int64_t> rg(511, 0), yb2(1021, 0);
  for (int y = 0; y < bgr.rows; ++y) {
    const uint8_t* p = bgr.ptr<uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x, p += 3) {
      const int b = p[0], g = p[1], r = p[2];
      ++rg[r - g + 255];
      ++yb2[r + g - 2 * b + 510];
    }
  }
  const int64_t count = static_cast<int64_t>(bgr.total());
  const auto s_rg = trimmed_stats(rg, count, [](size_t i) { return static_cast<double>(i) - 255.0; },
                                  o.convention);
  const auto s_yb = trimmed_stats(
      yb2, count, [](size_t i) { return (static_cast<double>(i) - 510.0) * 0.5; }, o.convention);
  const double mean_norm = std::sqrt(s_rg.mean * s_rg.mean + s_yb.mean * s_yb.mean);
  const double spread = std::sqrt(s_rg.variance + s_yb.variance);
  return -0.0268 * mean_norm + 0.1586 * spread;
}

// UISM without full-size temporaries. Per channel, FUnIE's edge map is
// (Sobel magnitude * 255 / max magnitude) * channel, and EME sums
// log(block max / block min) of it. The global factor 255 / max cancels in
// every ratio, and squaring is monotonic, so the block extremes are taken on
// g = (dx^2 + dy^2) * v^2 and log(max/min) = 0.5 log(gmax/gmin): no sqrt, no
// scaling pass, one sweep over the image. Borders mirror like scipy's
// 'reflect' (row -1 is row 0). Blocks with a zero minimum add nothing, as in
// the reference code.
double uism_unchecked(const cv::Mat& bgr, const UiqmOptions& o) {
  const int width = bgr.cols, height = bgr.rows, bs = o.block_size;
  const int k1 = width / bs, k2 = height / bs;
  // Planar copies (kept per thread, so repeated calls do not allocate).
  thread_local cv::Mat planes[3];
  cv::split(bgr, planes);
  std::vector<float> g(width);
  std::vector<float> block_max(k1), block_min(k1);
  double eme_sum[3] = {0, 0, 0};
  for (int c = 0; c < 3; ++c) {
    const cv::Mat& plane = planes[c];
    for (int y = 0; y < k2 * bs; ++y) {
      const uint8_t* up = plane.ptr<uint8_t>(std::max(y - 1, 0));
      const uint8_t* mid = plane.ptr<uint8_t>(y);
      const uint8_t* down = plane.ptr<uint8_t>(std::min(y + 1, height - 1));
      const auto at = [&](int x) {
        const int l = std::max(x - 1, 0), r = std::min(x + 1, width - 1);
        const int dx = (up[r] - up[l]) + 2 * (mid[r] - mid[l]) + (down[r] - down[l]);
        const int dy = (down[l] + 2 * down[x] + down[r]) - (up[l] + 2 * up[x] + up[r]);
        const float v = mid[x];
        return static_cast<float>(dx * dx + dy * dy) * (v * v);
      };
      g[0] = at(0);
      for (int x = 1; x < width - 1; ++x) {  // the hot loop: no clamping, vectorisable
        const int dx = (up[x + 1] - up[x - 1]) + 2 * (mid[x + 1] - mid[x - 1]) + (down[x + 1] - down[x - 1]);
        const int dy = (down[x - 1] + 2 * down[x] + down[x + 1]) - (up[x - 1] + 2 * up[x] + up[x + 1]);
        const float v = mid[x];
        g[x] = static_cast<float>(dx * dx + dy * dy) * (v * v);
      }
      if (width > 1) g[width - 1] = at(width - 1);
      if (y % bs == 0) {
        std::fill(block_max.begin(), block_max.end(), 0.0f);
        std::fill(block_min.begin(), block_min.end(), std::numeric_limits<float>::max());
      }
      for (int bx = 0; bx < k1; ++bx) {
        float mx = block_max[bx], mn = block_min[bx];
        for (int x = bx * bs; x < (bx + 1) * bs; ++x) {
          mx = std::max(mx, g[x]);
          mn = std::min(mn, g[x]);
        }
        block_max[bx] = mx;
        block_min[bx] = mn;
      }
      if (y % bs == bs - 1)
        for (int bx = 0; bx < k1; ++bx)
          if (block_min[bx] > 0.0f && block_max[bx] > 0.0f)
            eme_sum[c] += 0.5 * std::log(static_cast<double>(block_max[bx]) / block_min[bx]);
    }
  }
  // lambda for B, G, R; FUnIE's 0.144 for blue is a typo of the paper's 0.114.
  const double lambda_b = o.convention == Convention::kCompatible ? 0.144 : 0.114;
  const double lambdas[3] = {lambda_b, 0.587, 0.299};
  const double block_weight = 2.0 / (static_cast<double>(k1) * k2);
  double total = 0.0;
  for (int c = 0; c < 3; ++c) total += lambdas[c] * block_weight * eme_sum[c];
  return total;
}

double uiconm_unchecked(const cv::Mat& bgr, const UiqmOptions& o) {
  const int bs = o.block_size;
  const int k1 = bgr.cols / bs, k2 = bgr.rows / bs;
  double sum = 0.0;
  for (int by = 0; by < k2; ++by) {
    for (int bx = 0; bx < k1; ++bx) {
      int mx = 0, mn = 255;
      for (int y = by * bs; y < (by + 1) * bs; ++y) {
        const uint8_t* p = bgr.ptr<uint8_t>(y) + 3 * bx * bs;
        for (int i = 0; i < 3 * bs; ++i) {
          mx = std::max<int>(mx, p[i]);
          mn = std::min<int>(mn, p[i]);
        }
      }
      const int top = mx - mn, bot = mx + mn;
      if (top == 0 || bot == 0) continue;
      const double ratio = static_cast<double>(top) / bot;
      sum += ratio * std::log(ratio);
    }
  }
  return -1.0 / (static_cast<double>(k1) * k2) * sum;
}

// The checks of the luma statistics, which read a BGR or a gray frame.
void require_bgr8_or_gray8(const cv::Mat& img, const char* fn) {
  if (img.empty()) throw std::invalid_argument(std::string(fn) + ": image is empty");
  if (img.type() != CV_8UC1 && img.type() != CV_8UC3)
    throw std::invalid_argument(std::string(fn) + ": wants an 8-bit BGR or gray image, got " + describe_type(img));
}

// The unrounded luma of pixel c of a row (BT.601 weights): a dark frame's few
// grey levels would quantise a spread measured on rounded values.
inline double luma_at(const uchar* row, int c, bool gray) {
  return gray ? row[c] : 0.114 * row[3 * c] + 0.587 * row[3 * c + 1] + 0.299 * row[3 * c + 2];
}

}  // namespace

double average_brightness(const cv::Mat& img) {
  if (img.empty()) throw std::invalid_argument("average_brightness: image is empty");
  if (img.type() == CV_8UC1) return kBrightnessScale * cv::mean(img)[0] / 255.0;
  if (img.type() != CV_8UC3)
    throw std::invalid_argument("average_brightness: wants an 8-bit BGR or gray image, got " +
                                describe_type(img));
  const cv::Scalar m = cv::mean(img);  // B, G, R
  return kBrightnessScale * (0.114 * m[0] + 0.587 * m[1] + 0.299 * m[2]) / 255.0;
}

double rms_contrast(const cv::Mat& img) {
  require_bgr8_or_gray8(img, "rms_contrast");
  // One pass over the unrounded luma, no frame-sized buffer.
  const bool gray = img.type() == CV_8UC1;
  double sum = 0, sum_sq = 0;
  for (int r = 0; r < img.rows; ++r) {
    const uchar* p = img.ptr<uchar>(r);
    double row_sum = 0, row_sq = 0;
    for (int c = 0; c < img.cols; ++c) {
      const double y = luma_at(p, c, gray);
      row_sum += y;
      row_sq += y * y;
    }
    sum += row_sum;
    sum_sq += row_sq;
  }
  const double n = static_cast<double>(img.total());
  const double mean = sum / n;
  if (!(mean > 0)) return 0.0;
  return std::sqrt(std::max(0.0, sum_sq / n - mean * mean)) / mean;
}

double block_contrast(const cv::Mat& img) {
  require_bgr8_or_gray8(img, "block_contrast");
  constexpr int b = kBlockContrastSide;
  if (img.rows < b || img.cols < b)
    throw std::invalid_argument("block_contrast: image is " + std::to_string(img.cols) + "x" +
                                std::to_string(img.rows) + ", needs at least 32x32");
  const bool gray = img.type() == CV_8UC1;
  const int nx = img.cols / b, ny = img.rows / b;
  // One pass, a row of blocks at a time, over the unrounded luma.
  std::vector<double> sum(nx), sq(nx), ratios;
  ratios.reserve(static_cast<size_t>(nx) * ny);
  const double n = static_cast<double>(b) * b;
  for (int by = 0; by < ny; ++by) {
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(sq.begin(), sq.end(), 0.0);
    for (int r = by * b; r < (by + 1) * b; ++r) {
      const uchar* p = img.ptr<uchar>(r);
      for (int bx = 0; bx < nx; ++bx) {
        double s = 0, s2 = 0;
        for (int c = bx * b; c < (bx + 1) * b; ++c) {
          const double y = luma_at(p, c, gray);
          s += y;
          s2 += y * y;
        }
        sum[bx] += s;
        sq[bx] += s2;
      }
    }
    for (int bx = 0; bx < nx; ++bx) {
      const double mean = sum[bx] / n;
      if (mean < 1.0) continue;  // a black block has no contrast to read
      ratios.push_back(std::sqrt(std::max(0.0, sq[bx] / n - mean * mean)) / mean);
    }
  }
  if (ratios.empty()) return 0.0;
  const auto mid = ratios.begin() + static_cast<std::ptrdiff_t>((ratios.size() - 1) / 2);
  std::nth_element(ratios.begin(), mid, ratios.end());
  return *mid;
}

double noise_sigma(const cv::Mat& img) {
  require_bgr8_or_gray8(img, "noise_sigma");
  if (img.rows < 3 || img.cols < 3) throw std::invalid_argument("noise_sigma: image smaller than 3x3");
  thread_local cv::Mat grey_buf;
  const cv::Mat* g = &img;
  if (img.type() == CV_8UC3) {
    cv::cvtColor(img, grey_buf, cv::COLOR_BGR2GRAY);
    g = &grey_buf;
  }
  // The kernel is separable, [1 -2 1]^T [1 -2 1]: the horizontal second
  // difference of three rows, combined vertically, in integers (exact).
  const int w = g->cols, h = g->rows;
  std::vector<int> d0(w), d1(w), d2(w);
  auto second_diff = [&](int r, std::vector<int>& d) {
    const uchar* p = g->ptr<uchar>(r);
    for (int c = 1; c + 1 < w; ++c) d[c] = p[c - 1] - 2 * p[c] + p[c + 1];
  };
  second_diff(0, d0);
  second_diff(1, d1);
  uint64_t sum = 0;
  for (int r = 2; r < h; ++r) {
    second_diff(r, d2);
    uint64_t row = 0;
    for (int c = 1; c + 1 < w; ++c) row += static_cast<uint64_t>(std::abs(d0[c] - 2 * d1[c] + d2[c]));
    sum += row;
    std::swap(d0, d1);
    std::swap(d1, d2);
  }
  const double n = static_cast<double>(w - 2) * (h - 2);
  return std::sqrt(3.14159265358979323846 / 2.0) * static_cast<double>(sum) / (6.0 * n);
}

double uicm(const cv::Mat& bgr, const UiqmOptions& o) {
  require_block_size(o, "uicm");
  require_bgr8(bgr, "uicm", kMinImageSide);
  return uicm_unchecked(bgr, o);
}

double uism(const cv::Mat& bgr, const UiqmOptions& o) {
  require_block_size(o, "uism");
  require_bgr8(bgr, "uism", min_side_for(o));
  return uism_unchecked(bgr, o);
}

double uiconm(const cv::Mat& bgr, const UiqmOptions& o) {
  require_block_size(o, "uiconm");
  require_bgr8(bgr, "uiconm", min_side_for(o));
  return uiconm_unchecked(bgr, o);
}

Uiqm uiqm(const cv::Mat& bgr, const UiqmOptions& o) {
  require_block_size(o, "uiqm");
  require_bgr8(bgr, "uiqm", min_side_for(o));
  Uiqm q{};
  q.uicm = uicm_unchecked(bgr, o);
  q.uism = uism_unchecked(bgr, o);
  q.uiconm = uiconm_unchecked(bgr, o);
  q.uiqm = 0.0282 * q.uicm + 0.2953 * q.uism + 3.5753 * q.uiconm;
  return q;
}

double uciqe(const cv::Mat& bgr, const UciqeOptions& o) {
  require_bgr8(bgr, "uciqe", kMinImageSide);
  // OpenCV 8-bit Lab: L*255/100, a+128, b+128; JOU-UIP divides all three by 255.
  // Lab is converted in strips of rows and chroma kept per pixel in a
  // per-thread buffer, so repeated calls allocate nothing large.
  constexpr int kStripRows = 16;
  const int width = bgr.cols;
  thread_local std::vector<float> chroma;
  chroma.resize(bgr.total());
  std::vector<float> lum_row(width);
  std::array<int64_t, 256> hist_l{};
  double sat_sum = 0.0, chroma_sum = 0.0;
  cv::Mat lab;
  for (int y0 = 0; y0 < bgr.rows; y0 += kStripRows) {
    const int y1 = std::min(y0 + kStripRows, bgr.rows);
    cv::cvtColor(bgr.rowRange(y0, y1), lab, cv::COLOR_BGR2Lab);
    for (int y = 0; y < lab.rows; ++y) {
      const uint8_t* p = lab.ptr<uint8_t>(y);
      float* c_row = &chroma[static_cast<size_t>(y0 + y) * width];
      for (int x = 0; x < width; ++x) ++hist_l[p[3 * x]];
      float row_sat = 0.0f, row_chroma = 0.0f;
      for (int x = 0; x < width; ++x) {
        const float l = p[3 * x] * (1.0f / 255.0f), a = p[3 * x + 1] * (1.0f / 255.0f),
                    b = p[3 * x + 2] * (1.0f / 255.0f);
        const float c2 = a * a + b * b;
        const float c = std::sqrt(c2);
        c_row[x] = c;
        row_chroma += c;
        // a, b carry the +128 offset, so chroma > 0.15 and the division is safe.
        row_sat += c / std::sqrt(c2 + l * l);
      }
      sat_sum += row_sat;
      chroma_sum += row_chroma;
    }
  }
  const double n = static_cast<double>(bgr.total());
  const float chroma_mean = static_cast<float>(chroma_sum / n);
  // JOU-UIP's "sigma_c" is sqrt(mean|1 - (mean(C)/C)^2|), not a standard deviation.
  double spread_sum = 0.0;
  for (int y = 0; y < bgr.rows; ++y) {
    const float* c_row = &chroma[static_cast<size_t>(y) * width];
    float row = 0.0f;
    for (int x = 0; x < width; ++x) {
      const float r = chroma_mean / c_row[x];
      row += std::fabs(1.0f - r * r);
    }
    spread_sum += row;
  }
  const double sigma_c = std::sqrt(spread_sum / n);

  // Luminance contrast between the 1% and 99% points of the cumulative histogram.
  int l_min = 255, l_max = 0;
  for (int v = 0; v < 256; ++v)
    if (hist_l[v] != 0) {
      l_min = std::min(l_min, v);
      l_max = std::max(l_max, v);
    }
  int v_low = -1, v_high = -1;
  int64_t cum = 0;
  for (int v = 0; v < 256; ++v) {
    cum += hist_l[v];
    const double cdf = static_cast<double>(cum) / n;
    if (v_low < 0 && cdf > 0.01) v_low = v;
    if (v_high < 0 && cdf >= 0.99) v_high = v;
  }
  double con_l = 0.0;
  if (o.convention == Convention::kPaper) {
    con_l = (v_high - v_low) / 255.0;
  } else if (l_max > l_min) {
    // np.histogram(L, 65536) spans [Lmin, Lmax]: the bin index of value v.
    const int nbins = 65536;
    const auto bin_of = [&](int v) {
      const double f = static_cast<double>(v - l_min) * nbins / (l_max - l_min);
      return std::min(static_cast<int>(std::floor(f)), nbins - 1);
    };
    con_l = static_cast<double>(bin_of(v_high) - bin_of(v_low)) / (nbins - 1);
  }
  const double mu_s = sat_sum / n;
  return 0.4680 * sigma_c + 0.2745 * con_l + 0.2576 * mu_s;
}

ImageQuality measure(const cv::Mat& bgr) {
  const Uiqm q = uiqm(bgr);
  ImageQuality r{};
  r.brightness = average_brightness(bgr);
  r.uicm = q.uicm;
  r.uism = q.uism;
  r.uiconm = q.uiconm;
  r.uiqm = q.uiqm;
  r.uciqe = uciqe(bgr);
  return r;
}

}  // namespace aie::metrics
