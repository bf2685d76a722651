#include "dcp_uti.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace aie::dcp_uti {
namespace {

// Share of the dark channel whose median chromaticity defines the water colour.
constexpr double kWaterReferenceFraction = 0.05;
// B is averaged over the accepted candidates within this top share of their
// brightness, so one noisy pixel does not set it.
constexpr double kBrightestShare = 0.1;

void require_bgr8(const cv::Mat& bgr, const char* fn) {
  if (bgr.empty()) throw std::invalid_argument(std::string(fn) + ": image is empty");
  if (bgr.type() != CV_8UC3)
    throw std::invalid_argument(std::string(fn) + ": wants an 8-bit BGR image, got " +
                                std::to_string(bgr.channels()) + " channel(s) of depth " +
                                std::to_string(bgr.depth()));
}

void require(bool ok, const char* fn, const std::string& what) {
  if (!ok) throw std::invalid_argument(std::string(fn) + ": " + what);
}

void check_settings(const DcpSettings& s, const char* fn) {
  require(s.patch_size >= 1 && s.patch_size <= 101, fn, "patch_size must be in [1, 101]");
  require(s.omega > 0.0 && s.omega <= 1.0, fn, "omega must be in (0, 1]");
  require(s.t0 > 0.0 && s.t0 < 1.0, fn, "t0 must be in (0, 1)");
  require(s.bright_fraction > 0.0 && s.bright_fraction <= 0.1, fn, "bright_fraction must be in (0, 0.1]");
  require(s.chroma_tolerance > 0.0 && s.chroma_tolerance <= 2.0, fn, "chroma_tolerance must be in (0, 2]");
  require(s.refine_radius >= 1 && s.refine_radius <= 500, fn, "refine_radius must be in [1, 500]");
  require(s.refine_eps > 0.0 && s.refine_eps <= 10.0, fn, "refine_eps must be in (0, 10]");
  require(s.refine_subsample >= 1 && s.refine_subsample <= 16, fn, "refine_subsample must be in [1, 16]");
  require(s.clarity >= 0.0 && s.clarity <= 10.0, fn, "clarity must be in [0, 10]");
  require(s.clarity_sigma > 0.0 && s.clarity_sigma <= 20.0, fn, "clarity_sigma must be in (0, 20]");
}

// The smallest dark-channel value v such that at least `count` pixels are >= v.
int top_threshold(const cv::Mat& dark, int64_t count) {
  std::array<int64_t, 256> hist{};
  for (int y = 0; y < dark.rows; ++y) {
    const uint8_t* p = dark.ptr<uint8_t>(y);
    for (int x = 0; x < dark.cols; ++x) ++hist[p[x]];
  }
  int64_t seen = 0;
  for (int v = 255; v >= 0; --v) {
    seen += hist[v];
    if (seen >= count) return v;
  }
  return 0;
}

struct Candidate {
  int dark;  // dark-channel value
  int sum;   // B + G + R
  cv::Vec3b colour;
};

}  // namespace

cv::Mat dark_channel(const cv::Mat& bgr, int patch_size) {
  require_bgr8(bgr, "dark_channel");
  require(patch_size >= 1, "dark_channel", "patch_size must be >= 1");
  cv::Mat min_rgb(bgr.size(), CV_8UC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const uint8_t* p = bgr.ptr<uint8_t>(y);
    uint8_t* d = min_rgb.ptr<uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x, p += 3) d[x] = std::min(p[0], std::min(p[1], p[2]));
  }
  // A rectangular erosion is OpenCV's separable, vectorised running minimum;
  // the default border (the type's maximum) leaves the minimum unaffected.
  cv::Mat dark;
  cv::erode(min_rgb, dark, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(patch_size, patch_size)));
  return dark;
}

cv::Vec3d estimate_background(const cv::Mat& bgr, const cv::Mat& dark, const DcpSettings& s,
                              DcpReport* report) {
  require_bgr8(bgr, "estimate_background");
  require(dark.type() == CV_8UC1 && dark.size() == bgr.size(), "estimate_background",
          "dark channel must be 8-bit with the image's size");
  const int64_t n = static_cast<int64_t>(bgr.total());
  // The pool: the top 5% of the dark channel, which is mostly water even when
  // a lamp or a white object fills all of the top 0.1%.
  const int pool_level =
      top_threshold(dark, std::max<int64_t>(1, std::llround(kWaterReferenceFraction * static_cast<double>(n))));
  // Water colour: the pool's median chromaticity per channel, from
  // histograms in 1/4096 steps (no sort of the pool).
  constexpr int kChromaBins = 4096;
  std::vector<Candidate> pool;
  pool.reserve(static_cast<size_t>(kWaterReferenceFraction * static_cast<double>(n)) + 64);
  std::vector<int> chroma_hist(static_cast<size_t>(3) * (kChromaBins + 1), 0);
  const auto chroma_of = [](const cv::Vec3b& c, int k) {
    const int sum = c[0] + c[1] + c[2];
    return sum > 0 ? static_cast<float>(c[k]) / sum : 1.0f / 3.0f;
  };
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y);
    const uint8_t* d = dark.ptr<uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      if (d[x] < pool_level) continue;
      pool.push_back({d[x], p[x][0] + p[x][1] + p[x][2], p[x]});
      for (int k = 0; k < 3; ++k)
        ++chroma_hist[k * (kChromaBins + 1) + static_cast<int>(chroma_of(p[x], k) * kChromaBins)];
    }
  }
  double water[3];
  for (int k = 0; k < 3; ++k) {
    const int* h = &chroma_hist[k * (kChromaBins + 1)];
    const int64_t half = static_cast<int64_t>(pool.size()) / 2;
    int64_t cum = 0;
    int bin = 0;
    while (bin < kChromaBins && cum + h[bin] <= half) cum += h[bin++];
    water[k] = (bin + 0.5) / kChromaBins;
  }
  // Chromatic consistency: keep the pool pixels whose colour is the water's.
  std::vector<Candidate> consistent;
  if (s.chromatic_check) {
    consistent.reserve(pool.size());
    for (const auto& c : pool) {
      double dist = 0;
      for (int k = 0; k < 3; ++k) dist += std::fabs(chroma_of(c.colour, k) - water[k]);
      if (dist <= s.chroma_tolerance) consistent.push_back(c);
    }
  } else {
    consistent = pool;
  }
  const size_t rejected = pool.size() - consistent.size();
  const bool fallback = consistent.empty();
  if (fallback) consistent = pool;  // reported below; cannot happen unless the pool is degenerate
  // Candidates: the brightest bright_fraction of the dark channel among them.
  const size_t want = static_cast<size_t>(
      std::clamp<int64_t>(std::llround(s.bright_fraction * static_cast<double>(n)), 1,
                          static_cast<int64_t>(consistent.size())));
  std::nth_element(consistent.begin(), consistent.begin() + (want - 1), consistent.end(),
                   [](const Candidate& a, const Candidate& b) { return a.dark > b.dark; });
  consistent.resize(want);
  // B: the brightest candidates (by B+G+R), averaged over their top 10%.
  std::sort(consistent.begin(), consistent.end(),
            [](const Candidate& a, const Candidate& b) { return a.sum > b.sum; });
  const size_t take = std::max<size_t>(1, static_cast<size_t>(kBrightestShare * static_cast<double>(want)));
  cv::Vec3d b(0, 0, 0);
  for (size_t i = 0; i < take; ++i)
    for (int k = 0; k < 3; ++k) b[k] += consistent[i].colour[k];
  b /= static_cast<double>(take);
  if (report != nullptr) {
    report->background = b;
    report->candidates = static_cast<int>(want);
    report->rejected = static_cast<int>(rejected);
    report->background_fallback = fallback;
  }
  return b;
}

namespace {

// Fast guided filter (He & Sun 2015) of the transmission, with the gray image
// as guide: the linear coefficients a, b are found on a grid `sub` times
// smaller and upsampled; t = a * I + b is then evaluated per pixel by the
// caller. dark_norm holds min_Omega(min_c U/B) in 1/255 steps.
void guided_coefficients(const cv::Mat& gray, const cv::Mat& dark_norm, const DcpSettings& s,
                         cv::Mat& a_full, cv::Mat& b_full) {
  const int sub = std::max(1, std::min({s.refine_subsample, gray.cols / 2, gray.rows / 2}));
  const cv::Size small((gray.cols + sub - 1) / sub, (gray.rows + sub - 1) / sub);
  cv::Mat gray_s, dark_s;
  if (sub > 1) {
    cv::resize(gray, gray_s, small, 0, 0, cv::INTER_AREA);
    cv::resize(dark_norm, dark_s, small, 0, 0, cv::INTER_AREA);
  } else {
    gray_s = gray;
    dark_s = dark_norm;
  }
  cv::Mat guide, t;
  gray_s.convertTo(guide, CV_32F, 1.0 / 255.0);
  dark_s.convertTo(t, CV_32F, -s.omega / 255.0, 1.0);  // eq. (9), affine so it commutes with the averaging
  const int r = std::max(1, s.refine_radius / sub);
  const cv::Size box(2 * r + 1, 2 * r + 1);
  const auto mean = [&](const cv::Mat& m) {
    cv::Mat out;
    cv::boxFilter(m, out, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
    return out;
  };
  const cv::Mat mean_i = mean(guide), mean_t = mean(t);
  const cv::Mat var_i = mean(guide.mul(guide)) - mean_i.mul(mean_i);
  const cv::Mat cov_it = mean(guide.mul(t)) - mean_i.mul(mean_t);
  cv::Mat a;
  // var_i may be a hair below 0 in float: max() keeps the denominator >= eps.
  cv::divide(cov_it, cv::max(var_i, 0.0) + s.refine_eps, a);
  const cv::Mat b = mean_t - a.mul(mean_i);
  if (sub > 1) {
    cv::resize(mean(a), a_full, gray.size(), 0, 0, cv::INTER_LINEAR);
    cv::resize(mean(b), b_full, gray.size(), 0, 0, cv::INTER_LINEAR);
  } else {
    a_full = mean(a);
    b_full = mean(b);
  }
}

}  // namespace

void DcpUtiProcessor::run(const cv::Mat& bgr, cv::Mat& dst, const DcpSettings& s, DcpReport* report) {
  require_bgr8(bgr, "dcp_uti");
  require(bgr.cols >= 2 && bgr.rows >= 2, "dcp_uti",
          "image " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) + " is too small (needs 2x2)");
  require(dst.data == nullptr || dst.data != bgr.data, "dcp_uti", "dst must not alias the input");
  check_settings(s, "dcp_uti");
  DcpReport local;
  DcpReport& rep = report != nullptr ? *report : local;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(s.patch_size, s.patch_size));

  // Planar copies: every per-pixel loop below then runs on contiguous rows
  // and vectorises.
  cv::split(bgr, planes_);
  // Dark channel and background light.
  cv::min(planes_[0], planes_[1], dark_);
  cv::min(dark_, planes_[2], dark_);
  cv::erode(dark_, dark_, kernel);
  const cv::Vec3d bl = estimate_background(bgr, dark_, s, &rep);

  // Raw transmission, eq. (9): min_Omega(min_c U^c / B^c) through a table per
  // channel, in 1/255 steps and capped at 1 (brighter than B means no haze).
  // B^c is taken as at least 1 so a black channel of B cannot divide by zero.
  float scale[3];
  for (int c = 0; c < 3; ++c) scale[c] = static_cast<float>(255.0 / std::max(bl[c], 1.0));
  min_norm_.create(bgr.size(), CV_8UC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const uint8_t* pb = planes_[0].ptr<uint8_t>(y);
    const uint8_t* pg = planes_[1].ptr<uint8_t>(y);
    const uint8_t* pr = planes_[2].ptr<uint8_t>(y);
    uint8_t* d = min_norm_.ptr<uint8_t>(y);
    const int w = bgr.cols;
    const float s0 = scale[0], s1 = scale[1], s2 = scale[2];
    for (int x = 0; x < w; ++x) {
      const float m = std::min(std::min(pb[x] * s0, pg[x] * s1), std::min(pr[x] * s2, 255.0f));
      d[x] = static_cast<uint8_t>(static_cast<int>(m + 0.5f));
    }
  }
  cv::erode(min_norm_, dark_norm_, kernel);
  if (s.refine) {
    cv::cvtColor(bgr, gray_, cv::COLOR_BGR2GRAY);
    guided_coefficients(gray_, dark_norm_, s, a_full_, b_full_);
  }

  // Recovery, eq. (10), with t clamped to [t0, 1].
  const float b[3] = {static_cast<float>(bl[0]), static_cast<float>(bl[1]), static_cast<float>(bl[2])};
  const float t0 = static_cast<float>(s.t0), omega_step = static_cast<float>(s.omega / 255.0);
  for (auto& o : out_planes_) o.create(bgr.size(), CV_8UC1);
  // Locals, not members or bgr.cols: the uint8_t stores below may alias any
  // memory, and the loops vectorise only when nothing needs reloading.
  const int width = bgr.cols;
  const bool refine = s.refine;
  double t_sum = 0;
  std::vector<float> t_buffer(width);
  float* const inv_t = t_buffer.data();
  for (int y = 0; y < bgr.rows; ++y) {
    if (refine) {
      const float* a = a_full_.ptr<float>(y);
      const float* bb = b_full_.ptr<float>(y);
      const uint8_t* g = gray_.ptr<uint8_t>(y);
      for (int x = 0; x < width; ++x) inv_t[x] = a[x] * (g[x] * (1.0f / 255.0f)) + bb[x];
    } else {
      const uint8_t* dn = dark_norm_.ptr<uint8_t>(y);
      for (int x = 0; x < width; ++x) inv_t[x] = 1.0f - omega_step * dn[x];
    }
    float row_sum = 0;
    for (int x = 0; x < width; ++x) {
      // max(t0, NaN) is t0 with this operand order, so NaN cannot pass.
      const float tx = std::min(std::max(t0, inv_t[x]), 1.0f);
      inv_t[x] = 1.0f / tx;
      row_sum += tx;
    }
    t_sum += row_sum;
    for (int c = 0; c < 3; ++c) {
      const uint8_t* p = planes_[c].ptr<uint8_t>(y);
      uint8_t* d = out_planes_[c].ptr<uint8_t>(y);
      const float bc = b[c];
      for (int x = 0; x < width; ++x) {
        // Clamp, then round half up: branch-free so the loop vectorises.
        const float v = std::min(std::max((p[x] - bc) * inv_t[x] + bc, 0.0f), 255.0f);
        d[x] = static_cast<uint8_t>(static_cast<int>(v + 0.5f));
      }
    }
  }
  rep.mean_transmission = t_sum / static_cast<double>(bgr.total());
  cv::Mat& restored = s.clarity > 0.0 ? restored_ : dst;
  cv::merge(out_planes_, 3, restored);

  if (s.clarity > 0.0) {
    // Clarity: unsharp masking of the restored image, E + clarity (E - G_sigma * E),
    // the kernel cut at +-2 sigma.
    const int k = 2 * static_cast<int>(std::ceil(2.0 * s.clarity_sigma)) + 1;
    cv::GaussianBlur(restored_, blurred_, cv::Size(k, k), s.clarity_sigma, s.clarity_sigma, cv::BORDER_REPLICATE);
    cv::addWeighted(restored_, 1.0 + s.clarity, blurred_, -s.clarity, 0.0, dst);
  }
}

void dcp_uti(const cv::Mat& bgr, cv::Mat& dst, const DcpSettings& s, DcpReport* report) {
  DcpUtiProcessor processor;
  processor.run(bgr, dst, s, report);
}

}  // namespace aie::dcp_uti
