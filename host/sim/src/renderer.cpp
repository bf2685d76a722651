#include "aie/sim/renderer.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "random.hpp"

namespace aie::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.141592653589793;

enum Surface : int { kNone = 0, kFloor = 1, kWall = 2 };

// Standard-normal quantiles at 4096 evenly spaced probabilities: drawing an
// index from 12 random bits gives a fast, deterministic Gaussian sample.
const std::array<float, 4096>& gaussian_table() {
  static const std::array<float, 4096> table = [] {
    std::array<float, 4096> t{};
    for (int i = 0; i < 4096; ++i) {
      const double p = (i + 0.5) / 4096.0;
      // Acklam-style rational approximation is overkill here; invert erf by Newton.
      double x = 0;
      for (int it = 0; it < 50; ++it) {
        const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
        const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2 * kPi);
        x -= (cdf - p) / std::max(pdf, 1e-12);
      }
      t[i] = static_cast<float>(x);
    }
    return t;
  }();
  return table;
}

// Linear [0,1] sensor signal -> 8-bit with the sRGB transfer curve (a linear
// toe, then gamma 1/2.4), as camera pipelines do.
const std::array<uchar, 16385>& gamma_table() {
  static const std::array<uchar, 16385> table = [] {
    std::array<uchar, 16385> t{};
    for (int i = 0; i <= 16384; ++i) {
      const double x = i / 16384.0;
      const double y = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
      t[i] = cv::saturate_cast<uchar>(255.0 * y);
    }
    return t;
  }();
  return table;
}

}  // namespace

Renderer::Renderer(const Scene& scene, const camera::PinholeCamera& camera)
    : scene_(scene), camera_(camera) {
  if (camera.width < 2 || camera.height < 2 || !(camera.fx > 0) || !(camera.fy > 0))
    throw std::invalid_argument("renderer: camera needs a size >= 2x2 and positive focal lengths");
  rays_.resize(static_cast<size_t>(camera.width) * camera.height);
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u)
      rays_[static_cast<size_t>(v) * camera.width + u] = camera.unproject({u, v}).cast<float>();
}

double Renderer::intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, int& surface, double* dhdx,
                           double* dhdy) const {
  const SceneOptions& pool = scene_.options();
  // Exit of the pool box through a wall.
  double t_wall = kInf;
  if (d.x() > 0) t_wall = std::min(t_wall, (pool.length - o.x()) / d.x());
  if (d.x() < 0) t_wall = std::min(t_wall, -o.x() / d.x());
  if (d.y() > 0) t_wall = std::min(t_wall, (pool.width - o.y()) / d.y());
  if (d.y() < 0) t_wall = std::min(t_wall, -o.y() / d.y());
  const double t_top = d.z() > 0 ? (pool.depth - o.z()) / d.z() : kInf;

  if (d.z() < 0) {
    // Conservative march: where |grad h| <= L, the vertical gap g above the
    // floor cannot close faster than (|d.z| + L |d_xy|) per unit t, so a step
    // of g / that never passes the first intersection. L is the local bound,
    // valid while the step stays within the scene's step reach. Then Newton.
    const double dxy = std::sqrt(d.x() * d.x() + d.y() * d.y());
    const double max_step = dxy > 0 ? scene_.max_step_reach() / dxy : kInf;
    double t = std::max(0.0, (o.z() - scene_.max_height()) / -d.z());
    bool beyond_wall = false;
    for (int i = 0; i < 200; ++i) {
      if (t > t_wall) { beyond_wall = true; break; }
      const double x = o.x() + t * d.x(), y = o.y() + t * d.y(), z = o.z() + t * d.z();
      // Above every floor point within reach: descend to that bound at once.
      const double bound_gap = z - scene_.local_height_bound(x, y);
      if (bound_gap > 1e-3) {
        t += std::min(bound_gap / -d.z(), max_step);
        continue;
      }
      const double gap = z - scene_.height(x, y);
      if (gap < 8e-3) break;  // close enough for Newton to take over
      const double closing = -d.z() + scene_.local_slope_bound(x, y) * dxy;
      t += std::min(gap / closing, max_step);
    }
    if (!beyond_wall) {
      double gx = 0, gy = 0;
      for (int k = 0; k < 8; ++k) {
        const double x = o.x() + t * d.x(), y = o.y() + t * d.y(), z = o.z() + t * d.z();
        const double f = z - scene_.height_and_gradient(x, y, gx, gy);
        if (std::abs(f) < 1e-7) break;
        const double fp = d.z() - gx * d.x() - gy * d.y();
        if (fp > -1e-12) break;
        const double step = f / fp;
        t -= step;
        // Quadratic convergence: after a step of 50 um the remaining error is
        // about curvature x step^2, below a micrometre.
        if (std::abs(step) < 5e-5) break;
      }
      if (t <= t_wall) {
        surface = kFloor;
        if (dhdx) *dhdx = gx;  // at the last Newton point, within 0.1 um of the hit
        if (dhdy) *dhdy = gy;
        return t;
      }
    }
  }
  if (t_wall < t_top && t_wall < kInf) {
    surface = kWall;
    return t_wall;
  }
  surface = kNone;
  return t_top;
}

void Renderer::render_geometry(const Eigen::Isometry3d& T_wc, RenderOutput& out) const {
  const int W = camera_.width, H = camera_.height;
  out.range.create(H, W, CV_32F);
  out.surface_id.create(H, W, CV_8U);
  const Eigen::Matrix3d R = T_wc.linear();
  const Eigen::Vector3d o = T_wc.translation();
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      float* range = out.range.ptr<float>(v);
      uchar* id = out.surface_id.ptr<uchar>(v);
      for (int u = 0; u < W; ++u) {
        const Eigen::Vector3d d = R * rays_[static_cast<size_t>(v) * W + u].cast<double>();
        int surface = kNone;
        const double t = intersect(o, d, surface);
        range[u] = static_cast<float>(t * d.norm());
        id[u] = static_cast<uchar>(surface);
      }
    }
  });
}

void Renderer::render(const Eigen::Isometry3d& T_wc, const WaterParams& w, std::uint64_t noise_seed,
                      RenderOutput& out) const {
  const int W = camera_.width, H = camera_.height;
  const SceneOptions& pool = scene_.options();
  out.range.create(H, W, CV_32F);
  out.surface_id.create(H, W, CV_8U);
  cv::Mat clear(H, W, CV_32FC3);    // unscattered direct signal + backscatter
  cv::Mat forward(H, W, CV_32FC3);  // small-angle scattered part of the direct signal (to blur)

  const Eigen::Matrix3d R = T_wc.linear();
  const Eigen::Vector3d o = T_wc.translation();
  const Eigen::Vector3d cam_z = R.col(2), cam_y = R.col(1);
  const double tilt = w.lamp_tilt_deg * kPi / 180.0;
  const Eigen::Vector3d lamp_axis = (std::cos(tilt) * cam_z + std::sin(tilt) * cam_y).normalized();

  // Per-channel coefficients as floats for the per-pixel loop.
  float c_beam[3], c_wide[3], k_down[3], veil[3], lamp_back[3], ambient_at_surface[3];
  const double cam_depth = std::max(0.0, pool.depth - o.z());
  for (int c = 0; c < 3; ++c) {
    const double a = w.absorption[c], b = w.scattering;
    c_beam[c] = static_cast<float>(a + b);                            // beam attenuation
    c_wide[c] = static_cast<float>(a + b * (1 - w.forward_fraction));  // all but forward scatter
    k_down[c] = static_cast<float>(a + 0.3 * b);                      // diffuse downwelling
    ambient_at_surface[c] = static_cast<float>(w.ambient_level * w.sun[c]);
    // Veiling light (eq. 3's B): light at the camera scattered towards it
    // (single-scattering albedo b / (a + b)); the lamp adds its own in its cone.
    veil[c] = static_cast<float>(0.35 * w.ambient_level * w.sun[c] * std::exp(-k_down[c] * cam_depth) * b / (a + b));
    lamp_back[c] = static_cast<float>(0.08 * w.lamp_power * b / (a + b));
  }
  const float lamp_power = static_cast<float>(w.lamp_power);
  const float exposure = static_cast<float>(w.exposure);
  const double cone_exp = w.lamp_cone_exponent;
  const bool cone_is_even_int = cone_exp == std::floor(cone_exp) && cone_exp >= 0 && cone_exp <= 16 &&
                                static_cast<int>(cone_exp) % 2 == 0;
  const auto cone = [&](float cosine) {
    if (cosine <= 0) return 0.0f;
    if (cone_is_even_int) {
      float c2 = cosine * cosine, result = 1.0f;
      for (int k = 0; k < static_cast<int>(cone_exp) / 2; ++k) result *= c2;
      return result;
    }
    return std::pow(cosine, static_cast<float>(cone_exp));
  };
  const double fx = camera_.fx;

  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      float* range_row = out.range.ptr<float>(v);
      uchar* id_row = out.surface_id.ptr<uchar>(v);
      cv::Vec3f* clear_row = clear.ptr<cv::Vec3f>(v);
      cv::Vec3f* fwd_row = forward.ptr<cv::Vec3f>(v);
      for (int u = 0; u < W; ++u) {
        const Eigen::Vector3d d = R * rays_[static_cast<size_t>(v) * W + u].cast<double>();
        const double dn = d.norm();
        const Eigen::Vector3d dir = d / dn;
        int surface = kNone;
        double gx = 0, gy = 0;
        const double t = intersect(o, d, surface, &gx, &gy);
        const double r = t * dn;
        range_row[u] = static_cast<float>(surface == kNone ? kInf : r);
        id_row[u] = static_cast<uchar>(surface);
        const bool lamp_on = w.lamp_power > 0;
        // Lamp cone intensity along this pixel's ray (lamp backscatter, lamp on the surface).
        const float ray_cone = lamp_on ? cone(static_cast<float>(dir.dot(lamp_axis))) : 0.0f;

        float radiance[3] = {0, 0, 0};
        const Eigen::Vector3d p = o + t * d;
        const float rf = static_cast<float>(r);
        if (surface == kFloor || surface == kWall) {
          Eigen::Vector3d n;
          cv::Vec3f albedo;
          if (surface == kFloor) {
            n = Eigen::Vector3d(-gx, -gy, 1.0).normalized();
            const double footprint = r / (fx * std::max(0.3, -n.dot(dir)));
            albedo = scene_.floor_texture().sample(p.x(), p.y(), footprint);
          } else {
            double along;  // distance along the perimeter, walls in order y=0, x=L, y=W, x=0
            if (std::abs(p.y()) < 1e-6 && d.y() < 0) { along = p.x(); n = {0, 1, 0}; }
            else if (std::abs(p.x() - pool.length) < 1e-6 && d.x() > 0) { along = pool.length + p.y(); n = {-1, 0, 0}; }
            else if (std::abs(p.y() - pool.width) < 1e-6 && d.y() > 0) { along = pool.length + pool.width + (pool.length - p.x()); n = {0, -1, 0}; }
            else { along = 2 * pool.length + pool.width + (pool.width - p.y()); n = {1, 0, 0}; }
            const double footprint = r / (fx * std::max(0.3, -n.dot(dir)));
            albedo = scene_.wall_texture().sample(along, pool.depth - p.z(), footprint);
          }
          // Daylight from above (sky term by the normal), attenuated on its way down.
          const float depth_p = static_cast<float>(std::max(0.0, pool.depth - p.z()));
          const float sky = static_cast<float>(0.35 + 0.65 * std::max(0.0, n.z()));
          // Lamp at the camera: cos^n cone, inverse square, attenuated out (and back, below).
          const float lamp_geom =
              lamp_on ? lamp_power * ray_cone * static_cast<float>(std::max(0.0, -n.dot(dir))) /
                            std::max(rf * rf, 0.01f)
                      : 0.0f;
          for (int c = 0; c < 3; ++c) {
            const float ambient = ambient_at_surface[c] * std::exp(-k_down[c] * depth_p) * sky;
            const float lamp = lamp_on ? lamp_geom * std::exp(-c_beam[c] * rf) : 0.0f;
            radiance[c] = albedo[c] * (ambient + lamp);
          }
        } else {
          // Water surface seen from below: bright diffuse daylight.
          for (int c = 0; c < 3; ++c) radiance[c] = 0.9f * ambient_at_surface[c];
        }
        for (int c = 0; c < 3; ++c) {
          const float t_beam = std::exp(-c_beam[c] * rf);  // eq. 3's t(x)
          const float t_wide = std::exp(-c_wide[c] * rf);
          const float background = veil[c] + lamp_back[c] * ray_cone;
          clear_row[u][c] = exposure * (radiance[c] * t_beam + background * (1 - t_beam));
          fwd_row[u][c] = exposure * radiance[c] * (t_wide - t_beam);
        }
      }
    }
  });

  // Forward scatter: the small-angle scattered light arrives blurred.
  const double sigma = w.forward_blur_px_per_m * w.scattering * 1.0 * (fx / 600.0);
  if (sigma > 0.3) cv::GaussianBlur(forward, forward, cv::Size(0, 0), sigma);
  cv::Mat signal = clear + forward;

  // Marine snow: particles at random depths in the view, lit by daylight and
  // lamp, seen through the water between them and the camera.
  if (w.snow_particles > 0) {
    Rng rng(derive_seed(noise_seed, 7));
    for (int i = 0; i < w.snow_particles; ++i) {
      // Particles of 0.3-1.5 mm between 0.2 and 1.5 m; near ones are larger
      // but fainter per pixel (the same light spread over a bigger blur).
      const double z = rng.uniform(0.2, 1.5);
      const double u = rng.uniform(0, W), v = rng.uniform(0, H);
      const double radius_px = std::max(0.6, rng.uniform(0.0003, 0.0015) * fx / z);
      const Eigen::Vector3d dir = (R * camera_.unproject({u, v})).normalized();
      const double light = w.ambient_level * 0.6 +
                           0.5 * w.lamp_power * cone(static_cast<float>(dir.dot(lamp_axis))) / std::max(z * z, 0.04);
      const double peak = w.exposure * w.snow_brightness * light * std::min(1.0, 1.5 / radius_px);
      cv::Vec3f add;
      for (int c = 0; c < 3; ++c) add[c] = static_cast<float>(peak * std::exp(-c_beam[c] * z));
      const int r0 = std::max(0, static_cast<int>(v - 3 * radius_px));
      const int r1 = std::min(H - 1, static_cast<int>(v + 3 * radius_px));
      const int c0 = std::max(0, static_cast<int>(u - 3 * radius_px));
      const int c1 = std::min(W - 1, static_cast<int>(u + 3 * radius_px));
      const double inv2s2 = 1.0 / (2 * radius_px * radius_px);
      for (int rr = r0; rr <= r1; ++rr)
        for (int cc = c0; cc <= c1; ++cc) {
          const double dd = (rr - v) * (rr - v) + (cc - u) * (cc - u);
          signal.at<cv::Vec3f>(rr, cc) += add * static_cast<float>(std::exp(-dd * inv2s2));
        }
    }
  }

  // Poisson-Gaussian sensor noise, then gamma and 8-bit quantisation. Each row
  // has its own random stream, so the result does not depend on threading.
  out.image.create(H, W, CV_8UC3);
  const auto& gauss = gaussian_table();
  const auto& gamma = gamma_table();
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      Rng rng(derive_seed(noise_seed, 1000 + static_cast<std::uint64_t>(v)));
      const cv::Vec3f* s = signal.ptr<cv::Vec3f>(v);
      uchar* dst = out.image.ptr<uchar>(v);
      std::uint64_t bits = 0;
      int bits_left = 0;
      for (int u = 0; u < W; ++u)
        for (int c = 0; c < 3; ++c) {
          if (bits_left < 12) { bits = rng.next(); bits_left = 64; }
          const float z = gauss[bits & 4095];
          bits >>= 12;
          bits_left -= 12;
          const float x = std::max(0.0f, s[u][c]);
          const float sd = std::sqrt(static_cast<float>(w.noise_shot) * x +
                                     static_cast<float>(w.noise_read * w.noise_read));
          const float noisy = std::clamp(x + sd * z, 0.0f, 1.0f);
          dst[3 * u + c] = gamma[static_cast<int>(noisy * 16384.0f + 0.5f)];
        }
    }
  });
}

}  // namespace aie::sim
