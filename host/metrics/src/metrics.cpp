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

// EME = 2/(k1 k2) * sum over blocks of log(max/min) of one edge map; blocks
// with a zero minimum add nothing (as the reference code does).
double eme(const cv::Mat& edge, int bs) {
  const int k1 = edge.cols / bs, k2 = edge.rows / bs;
  double sum = 0.0;
  for (int by = 0; by < k2; ++by) {
    for (int bx = 0; bx < k1; ++bx) {
      float mx = 0.0f, mn = std::numeric_limits<float>::max();
      for (int y = by * bs; y < (by + 1) * bs; ++y) {
        const float* row = edge.ptr<float>(y) + bx * bs;
        for (int x = 0; x < bs; ++x) {
          mx = std::max(mx, row[x]);
          mn = std::min(mn, row[x]);
        }
      }
      if (mn > 0.0f && mx > 0.0f) sum += std::log(static_cast<double>(mx) / mn);
    }
  }
  return 2.0 / (static_cast<double>(k1) * k2) * sum;
}

double uism_unchecked(const cv::Mat& bgr, const UiqmOptions& o) {
  cv::Mat channels[3];
  cv::split(bgr, channels);
  // lambda for R, G, B; FUnIE's 0.144 for blue is a typo of the paper's 0.114.
  const double lambda_b = o.convention == Convention::kCompatible ? 0.144 : 0.114;
  const double lambdas[3] = {lambda_b, 0.587, 0.299};  // indexed B, G, R
  double total = 0.0;
  cv::Mat f, dx, dy, mag;
  for (int c = 0; c < 3; ++c) {
    channels[c].convertTo(f, CV_32F);
    // scipy.ndimage.sobel's default border is 'reflect' = OpenCV BORDER_REFLECT.
    cv::Sobel(f, dx, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REFLECT);
    cv::Sobel(f, dy, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REFLECT);
    cv::magnitude(dx, dy, mag);
    double max_mag = 0.0;
    cv::minMaxLoc(mag, nullptr, &max_mag);
    // A flat channel has no edges: its EME is 0 (the reference code divides by 0 here).
    if (!(max_mag > 0.0)) continue;
    // Edge map = (Sobel magnitude scaled to 255 at its maximum) * channel.
    cv::multiply(mag, f, mag, 255.0 / max_mag);
    total += lambdas[c] * eme(mag, o.block_size);
  }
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
  static const std::vector<double> chroma_of = [] {
    std::vector<double> t(256 * 256);
    for (int a = 0; a < 256; ++a)
      for (int b = 0; b < 256; ++b) t[a * 256 + b] = std::hypot(a / 255.0, b / 255.0);
    return t;
  }();
  cv::Mat lab;
  cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);
  std::vector<int64_t> hist_ab(256 * 256, 0);
  std::array<int64_t, 256> hist_l{};
  double sat_sum = 0.0;
  for (int y = 0; y < lab.rows; ++y) {
    const uint8_t* p = lab.ptr<uint8_t>(y);
    for (int x = 0; x < lab.cols; ++x, p += 3) {
      const int ab = p[1] * 256 + p[2];
      ++hist_ab[ab];
      ++hist_l[p[0]];
      const double c = chroma_of[ab], l = p[0] / 255.0;
      const double den = std::sqrt(c * c + l * l);
      sat_sum += den > 0.0 ? c / den : 0.0;
    }
  }
  const double n = static_cast<double>(bgr.total());
  double chroma_sum = 0.0;
  for (size_t i = 0; i < hist_ab.size(); ++i)
    if (hist_ab[i] != 0) chroma_sum += static_cast<double>(hist_ab[i]) * chroma_of[i];
  const double chroma_mean = chroma_sum / n;
  // JOU-UIP's "sigma_c" is sqrt(mean|1 - (mean(C)/C)^2|), not a standard deviation.
  double spread_sum = 0.0;
  for (size_t i = 0; i < hist_ab.size(); ++i)
    if (hist_ab[i] != 0 && chroma_of[i] > 0.0) {
      const double r = chroma_mean / chroma_of[i];
      spread_sum += static_cast<double>(hist_ab[i]) * std::fabs(1.0 - r * r);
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
