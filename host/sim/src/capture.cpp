#include "aie/sim/capture.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "random.hpp"

namespace aie::sim {

namespace {

constexpr double kPi = 3.141592653589793;

// The paper camera's focal length at 640 px across, for the photo's rays.
constexpr double kFocalAt640 = 615.0;

double srgb(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
}

// The photo cropped to the camera's 4:3 and scaled to 640x480, so its noise
// and blur are per pixel of the frames the pipeline sees.
cv::Mat camera_framing(const cv::Mat& photo) {
  const double aspect = 4.0 / 3.0;
  cv::Rect roi(0, 0, photo.cols, photo.rows);
  if (photo.cols > aspect * photo.rows) {
    roi.width = static_cast<int>(std::lround(aspect * photo.rows));
    roi.x = (photo.cols - roi.width) / 2;
  } else {
    roi.height = static_cast<int>(std::lround(photo.cols / aspect));
    roi.y = (photo.rows - roi.height) / 2;
  }
  cv::Mat out;
  const cv::Mat crop = photo(roi);
  cv::resize(crop, out, cv::Size(640, 480), 0, 0, crop.cols > 640 ? cv::INTER_AREA : cv::INTER_CUBIC);
  return out;
}

}  // namespace

CaptureVariation draw_capture_variation(std::uint64_t seed) {
  Rng r(seed);
  CaptureVariation v;
  v.daylight_falloff = r.uniform(2.0, 3.5);
  // Some dives run with the lamps off or dimmed (dark frames lit evenly by
  // what daylight is left, no bright spot), deep-sea ROVs with lamps far
  // stronger than the presets' (bright lit seabed, black water around it).
  const double lamp_kind = r.uniform();
  v.lamp_gain = lamp_kind < 0.3 ? r.uniform(0.0, 0.2) : lamp_kind < 0.8 ? r.log_uniform(0.5, 2.0) : r.log_uniform(2.0, 8.0);
  v.lamp_cone_exponent = r.uniform(4.0, 20.0);
  v.lamp_tilt_deg = r.uniform(0.0, 20.0);
  v.exposure = r.uniform(0.8, 1.3);
  v.read_noise_gain = r.log_uniform(0.5, 3.0);
  v.black_level = r.uniform() < 0.5 ? r.uniform(0.0, 0.03) : 0.0;
  // Sharpness belongs to the scene, the optics and the encoder as much as to
  // the water: blur every class alike, so that only the veil tells turbidity.
  v.lens_blur_px = r.uniform(0.0, 2.5);
  v.vignetting = r.uniform(0.0, 0.4);
  v.jpeg_quality = r.uniform() < 0.5 ? static_cast<int>(r.uniform(35.0, 95.0)) : 0;
  return v;
}

void draw_camera_path(std::uint64_t seed, CaptureVariation& v, bool flat_pedestal) {
  Rng r(seed);
  // Underwater frames are blue-green; a camera's grey-world white balance
  // makes them neutral or, with a warm lamp in view, red-dominant.
  v.white_balance = r.uniform() < 0.5 ? r.uniform(0.3, 1.4) : 0.0;
  for (double& g : v.wb_gain) g = r.log_uniform(0.8, 1.25);
  // A lifted black is the camera's as often as the water's: analogue video
  // sits black at 7.5% (setup), and lens flare lifts it evenly.
  v.black_level = r.uniform() < 0.5 ? r.uniform(0.0, 0.075) : 0.0;
  // A black-level offset or flare is a larger share of a dim frame's signal
  // (the camera's gain raises it with the signal): drawn last, so that the
  // draws above keep their values.
  v.dark_offset = r.uniform() < 0.6 ? r.uniform(0.004, 0.02) : 0.0;
  if (!flat_pedestal) v.black_level = 0.0;
}

double pedestal_for_mean(const CaptureVariation& v, double mean) {
  const double gain = std::clamp(0.35 / std::max(mean, 1e-6), 1.0, 8.0);
  return std::max(v.black_level, std::min(0.1, v.dark_offset * gain));
}

WaterParams vary_water(const Condition& c, const CaptureVariation& v) {
  WaterParams w = c.to_params();
  w.ambient_level = std::pow(1.0 - c.darkness, v.daylight_falloff);
  w.lamp_power *= v.lamp_gain;
  w.lamp_cone_exponent = v.lamp_cone_exponent;
  w.lamp_tilt_deg = v.lamp_tilt_deg;
  w.exposure = v.exposure;
  w.noise_read *= v.read_noise_gain;
  return w;
}

void apply_capture(cv::Mat& bgr, const CaptureVariation& v) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw std::invalid_argument("apply_capture: wants an 8-bit BGR frame");
  const bool balance = v.white_balance > 0 || v.wb_gain[0] != 1.0 || v.wb_gain[1] != 1.0 || v.wb_gain[2] != 1.0;
  if (balance) {
    // In linear light, as a camera balances before its tone curve; gains
    // normalised to keep the frame's luminance.
    cv::Mat lut_lin(1, 256, CV_32F);
    for (int i = 0; i < 256; ++i) {
      const double x = i / 255.0;
      lut_lin.at<float>(i) = static_cast<float>(x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4));
    }
    cv::Mat lin(bgr.size(), CV_32FC3);
    for (int y = 0; y < bgr.rows; ++y) {
      const uchar* s = bgr.ptr<uchar>(y);
      float* d = lin.ptr<float>(y);
      for (int x = 0; x < 3 * bgr.cols; ++x) d[x] = lut_lin.at<float>(s[x]);
    }
    const cv::Scalar m = cv::mean(lin);
    const double lum = 0.0722 * m[0] + 0.7152 * m[1] + 0.2126 * m[2];
    double gain[3];
    for (int c = 0; c < 3; ++c) {
      const double awb = std::pow(lum / std::max(m[c], 1e-6), v.white_balance);
      gain[c] = std::clamp(awb, 0.25, 4.0) * v.wb_gain[c];
    }
    const double kept = lum / std::max(1e-9, 0.0722 * gain[0] * m[0] + 0.7152 * gain[1] * m[1] + 0.2126 * gain[2] * m[2]);
    for (int y = 0; y < bgr.rows; ++y) {
      const float* s = lin.ptr<float>(y);
      uchar* d = bgr.ptr<uchar>(y);
      for (int x = 0; x < bgr.cols; ++x)
        for (int c = 0; c < 3; ++c)
          d[3 * x + c] = cv::saturate_cast<uchar>(255.0 * srgb(s[3 * x + c] * gain[c] * kept));
    }
  }
  if (v.black_level > 0 || v.dark_offset > 0 || v.vignetting > 0) {
    cv::Mat f;
    bgr.convertTo(f, CV_32FC3, 1.0 / 255);
    double black = v.black_level;
    if (v.dark_offset > 0) {
      const cv::Scalar m = cv::mean(f);
      black = pedestal_for_mean(v, 0.0722 * m[0] + 0.7152 * m[1] + 0.2126 * m[2]);
    }
    const double cx = 0.5 * (f.cols - 1), cy = 0.5 * (f.rows - 1), r2max = cx * cx + cy * cy;
    for (int y = 0; y < f.rows; ++y) {
      auto* p = f.ptr<cv::Vec3f>(y);
      for (int x = 0; x < f.cols; ++x) {
        const double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / r2max;
        const float gain = static_cast<float>(1.0 - v.vignetting * r2);
        for (int ch = 0; ch < 3; ++ch)
          p[x][ch] = static_cast<float>(black) + static_cast<float>(1.0 - black) * p[x][ch] * gain;
      }
    }
    f.convertTo(bgr, CV_8UC3, 255.0);
  }
  if (v.lens_blur_px > 0.25) {
    const double sigma = v.lens_blur_px * bgr.cols / 640.0;
    cv::GaussianBlur(bgr, bgr, cv::Size(0, 0), sigma);
  }
  if (v.jpeg_quality > 0) {
    std::vector<uchar> buf;
    cv::imencode(".jpg", bgr, buf, {cv::IMWRITE_JPEG_QUALITY, v.jpeg_quality});
    bgr = cv::imdecode(buf, cv::IMREAD_COLOR);
  }
}

cv::Mat photo_in_water(const cv::Mat& photo_bgr8, const Condition& cond, const CaptureVariation& var, double near_m,
                       double far_m, std::uint64_t noise_seed) {
  if (photo_bgr8.empty() || photo_bgr8.type() != CV_8UC3)
    throw std::invalid_argument("photo_in_water: wants an 8-bit BGR photo");
  if (!(near_m > 0 && far_m >= near_m)) throw std::invalid_argument("photo_in_water: needs 0 < near <= far");
  const WaterParams w = vary_water(cond, var);
  const cv::Mat framed = camera_framing(photo_bgr8);
  const int W = framed.cols, H = framed.rows;
  const double f = kFocalAt640 * W / 640.0, cx = 0.5 * (W - 1), cy = 0.5 * (H - 1);
  const double tilt = w.lamp_tilt_deg * kPi / 180.0;
  const double lamp_axis[3] = {0.0, std::sin(tilt), std::cos(tilt)};  // camera frame, y down
  // The seabed 1.8 m down, the camera 1 m down: daylight reaching each (as the renderer's).
  double c_beam[3], c_wide[3], daylight[3], veil[3], lamp_back[3];
  for (int c = 0; c < 3; ++c) {
    const double a = w.absorption[c], b = w.scattering;
    const double k_down = a + 0.3 * b;
    c_beam[c] = a + b;
    c_wide[c] = a + b * (1 - w.forward_fraction);
    daylight[c] = w.ambient_level * w.sun[c] * std::exp(-k_down * 1.8);
    veil[c] = 0.35 * w.ambient_level * w.sun[c] * std::exp(-k_down * 1.0) * b / (a + b);
    lamp_back[c] = 0.08 * w.lamp_power * b / (a + b);
  }
  cv::Mat clear(H, W, CV_32FC3), forward(H, W, CV_32FC3);
  for (int v = 0; v < H; ++v) {
    // Range grows towards the top of the frame: an oblique view of the seabed.
    const double range = far_m + (near_m - far_m) * v / std::max(1, H - 1);
    const uchar* src = framed.ptr<uchar>(v);
    auto* cl = clear.ptr<cv::Vec3f>(v);
    auto* fw = forward.ptr<cv::Vec3f>(v);
    for (int u = 0; u < W; ++u) {
      const double dx = (u - cx) / f, dy = (v - cy) / f, n = std::sqrt(dx * dx + dy * dy + 1.0);
      const double cosine = (dx * lamp_axis[0] + dy * lamp_axis[1] + lamp_axis[2]) / n;
      const double cone = cosine > 0 ? std::pow(cosine, w.lamp_cone_exponent) : 0.0;
      const double lamp = w.lamp_power * cone * 0.7 / std::max(range * range, 0.01);
      for (int c = 0; c < 3; ++c) {
        // The photo's linear value as the albedo under a clear pool's daylight.
        const double albedo = std::pow(src[3 * u + c] / 255.0, 2.2) / 0.8;
        const double radiance = albedo * (daylight[c] + lamp * std::exp(-c_beam[c] * range));
        const double t_beam = std::exp(-c_beam[c] * range), t_wide = std::exp(-c_wide[c] * range);
        const double background = veil[c] + lamp_back[c] * cone;
        cl[u][c] = static_cast<float>(w.exposure * (radiance * t_beam + background * (1 - t_beam)));
        fw[u][c] = static_cast<float>(w.exposure * radiance * (t_wide - t_beam));
      }
    }
  }
  const double sigma = w.forward_blur_px_per_m * w.scattering * (f / 600.0);
  if (sigma > 0.3) cv::GaussianBlur(forward, forward, cv::Size(0, 0), sigma);
  const cv::Mat signal = clear + forward;
  cv::Mat out(H, W, CV_8UC3);
  Rng rng(noise_seed);
  for (int v = 0; v < H; ++v) {
    const auto* s = signal.ptr<cv::Vec3f>(v);
    uchar* dst = out.ptr<uchar>(v);
    for (int u = 0; u < W; ++u)
      for (int c = 0; c < 3; ++c) {
        const double x = std::max(0.0f, s[u][c]);
        const double sd = std::sqrt(w.noise_shot * x + w.noise_read * w.noise_read);
        dst[3 * u + c] = cv::saturate_cast<uchar>(255.0 * srgb(x + sd * rng.normal()));
      }
  }
  apply_capture(out, var);
  return out;
}

}  // namespace aie::sim
