#include "aie/sim/scene.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "random.hpp"

namespace aie::sim {

namespace {

constexpr double kPi = 3.141592653589793;

// Smooth compact bump: 1 at the centre, 0 with zero slope at radius 1.
double bump(double r_over_radius) {
  if (r_over_radius >= 1.0) return 0.0;
  const double s = 1.0 - r_over_radius * r_over_radius;
  return s * s;
}

// Adds band-limited value noise of one octave (cell size in pixels) to `dst`.
void add_octave(cv::Mat& dst, double cell_px, double amplitude, Rng& rng) {
  const int cols = std::max(2, static_cast<int>(std::ceil(dst.cols / cell_px)) + 2);
  const int rows = std::max(2, static_cast<int>(std::ceil(dst.rows / cell_px)) + 2);
  cv::Mat coarse(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) coarse.at<float>(r, c) = static_cast<float>(rng.uniform(-1, 1));
  cv::Mat fine;
  cv::resize(coarse, fine, cv::Size(static_cast<int>(cols * cell_px), static_cast<int>(rows * cell_px)),
             0, 0, cv::INTER_CUBIC);
  dst += fine(cv::Rect(0, 0, dst.cols, dst.rows)) * amplitude;
}

cv::Scalar bgr(double b, double g, double r) { return cv::Scalar(b, g, r); }

}  // namespace

// ---------------------------------------------------------------- MipTexture

void MipTexture::build_mips(const cv::Mat& level0, double texel_m) {
  levels.clear();
  texel = texel_m;
  levels.push_back(level0);
  while (levels.back().cols > 8 && levels.back().rows > 8) {
    cv::Mat down;
    cv::pyrDown(levels.back(), down);
    levels.push_back(down);
  }
}

namespace {
inline cv::Vec3f bilinear(const cv::Mat& img, double x, double y) {
  // x, y in texel units with texel centres at integers.
  const int maxc = img.cols - 1, maxr = img.rows - 1;
  x = std::clamp(x, 0.0, static_cast<double>(maxc));
  y = std::clamp(y, 0.0, static_cast<double>(maxr));
  const int x0 = std::min(static_cast<int>(x), maxc - 1);
  const int y0 = std::min(static_cast<int>(y), maxr - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const uchar* r0 = img.ptr<uchar>(y0) + 3 * x0;
  const uchar* r1 = img.ptr<uchar>(y0 + 1) + 3 * x0;
  cv::Vec3f out;
  for (int c = 0; c < 3; ++c) {
    const float top = r0[c] + fx * (r0[c + 3] - r0[c]);
    const float bottom = r1[c] + fx * (r1[c + 3] - r1[c]);
    out[c] = top + fy * (bottom - top);
  }
  return out;
}
}  // namespace

cv::Vec3f MipTexture::sample(double u_m, double v_m, double footprint_m) const {
  const int last = static_cast<int>(levels.size()) - 1;
  // Fast log2 (exponent + quadratic mantissa fit, error < 0.01 level): the
  // level only has to be smooth and monotonic.
  int exponent = 0;
  const double mantissa = std::frexp(std::max(footprint_m / texel, 1.0), &exponent) * 2.0 - 1.0;  // [0, 1)
  double level = (exponent - 1) + mantissa * (1.3465 - 0.3465 * mantissa);
  level = std::min(level, static_cast<double>(last));
  const int l0 = static_cast<int>(level);
  const int l1 = std::min(l0 + 1, last);
  const float w = static_cast<float>(level - l0);
  const double s0 = 1.0 / (texel * std::ldexp(1.0, l0));
  cv::Vec3f a = bilinear(levels[l0], u_m * s0 - 0.5, v_m * s0 - 0.5);
  if (w > 0.02f && l1 != l0) {  // below 2% the coarser level would not show
    const double s1 = s0 * 0.5;
    const cv::Vec3f b = bilinear(levels[l1], u_m * s1 - 0.5, v_m * s1 - 0.5);
    a = a * (1.0f - w) + b * w;
  }
  return a * (1.0f / 255.0f);
}

// --------------------------------------------------------------------- Scene

Scene::Scene(const SceneOptions& options, std::uint64_t seed) : options_(options) {
  if (!(options.length > 0.2 && options.width > 0.2 && options.depth > 0.2))
    throw std::invalid_argument("scene: pool length, width and depth must be > 0.2 m");
  if (!(options.height_cell > 0 && options.texel > 0 && options.wall_texel > 0))
    throw std::invalid_argument("scene: grid and texel sizes must be > 0");
  build_heights(derive_seed(seed, 1));
  build_floor_texture(derive_seed(seed, 2));
  build_wall_texture(derive_seed(seed, 3));
}

void Scene::build_heights(std::uint64_t seed) {
  Rng rng(seed);
  const SceneOptions& o = options_;
  inv_cell_ = 1.0 / o.height_cell;
  grid_cols_ = static_cast<int>(std::ceil(o.length / o.height_cell)) + 1;
  grid_rows_ = static_cast<int>(std::ceil(o.width / o.height_cell)) + 1;
  heights_.assign(static_cast<size_t>(grid_cols_) * grid_rows_, 0.0f);

  // Coral colonies: mounds made of a main dome and several lobes (brain/boulder
  // coral), kept away from the walls so the floor meets the walls at z ~ 0.
  colonies_.clear();
  struct Lobe { double x, y, r, h; };
  std::vector<Lobe> lobes;
  for (int i = 0; i < o.coral_colonies; ++i) {
    Colony c;
    c.radius = rng.uniform(0.10, 0.26);
    c.x = rng.uniform(0.15 + c.radius, o.length - 0.15 - c.radius);
    c.y = rng.uniform(0.15 + c.radius, o.width - 0.15 - c.radius);
    // Slope of the dome ~ 1.5 * height / radius: keep it below ~0.8.
    c.height = std::min(o.coral_max_height, rng.uniform(0.25, 0.5) * c.radius);
    colonies_.push_back(c);
    lobes.push_back({c.x, c.y, c.radius, c.height});
    const int n_lobes = 3 + static_cast<int>(rng.uniform() * 5);
    for (int k = 0; k < n_lobes; ++k) {
      const double a = rng.uniform(0, 2 * kPi), d = rng.uniform(0.2, 0.7) * c.radius;
      const double r = rng.uniform(0.25, 0.45) * c.radius;
      lobes.push_back({c.x + d * std::cos(a), c.y + d * std::sin(a), r, rng.uniform(0.2, 0.4) * r});
    }
  }
  // Scattered rocks.
  for (int i = 0; i < 60; ++i) {
    const double r = rng.log_uniform(0.02, 0.08);
    lobes.push_back({rng.uniform(0.1, o.length - 0.1), rng.uniform(0.1, o.width - 0.1), r,
                     rng.uniform(0.2, 0.45) * r});
  }
  const double ripple_dir = rng.uniform(0, kPi);
  const double ripple_k = 2 * kPi / rng.uniform(0.05, 0.09);
  const double ripple_phase = rng.uniform(0, 2 * kPi);
  const double rdx = std::cos(ripple_dir), rdy = std::sin(ripple_dir);

  for (int r = 0; r < grid_rows_; ++r) {
    const double y = r * o.height_cell;
    for (int c = 0; c < grid_cols_; ++c) {
      const double x = c * o.height_cell;
      // Sand ripples, 3 mm high, faded out near the walls.
      const double wall_dist = std::min(std::min(x, o.length - x), std::min(y, o.width - y));
      const double fade = std::clamp(wall_dist / 0.1, 0.0, 1.0);
      double h = fade * 0.0015 * (1.0 + std::sin(ripple_k * (x * rdx + y * rdy) + ripple_phase));
      // Overlapping mounds combine by a smooth maximum, like stacked coral.
      for (const Lobe& l : lobes) {
        const double dx = x - l.x, dy = y - l.y;
        if (std::abs(dx) >= l.r || std::abs(dy) >= l.r) continue;
        const double b = l.h * bump(std::sqrt(dx * dx + dy * dy) / l.r);
        h = std::max(h, b) + 0.3 * std::min(h, b);
      }
      heights_[static_cast<size_t>(r) * grid_cols_ + c] = static_cast<float>(h);
    }
  }
  max_height_ = *std::max_element(heights_.begin(), heights_.end());
  // Lipschitz bound of the bilinear surface: per cell, the largest x- and
  // y-differences bound the gradient components anywhere in that cell.
  // Tiles of 4 cm keep the largest cell bound; dilating by 3 tiles makes the
  // bound valid for any point within 2 tiles (the march's longest step).
  const double tile = 0.04;
  inv_tile_ = 1.0 / tile;
  step_reach_ = 2 * tile;
  tiles_x_ = static_cast<int>(std::ceil(o.length / tile));
  tiles_y_ = static_cast<int>(std::ceil(o.width / tile));
  std::vector<float> tiles(static_cast<size_t>(tiles_x_) * tiles_y_, 0.0f);
  std::vector<float> tile_heights(tiles.size(), 0.0f);
  max_slope_ = 0;
  for (int r = 0; r + 1 < grid_rows_; ++r)
    for (int c = 0; c + 1 < grid_cols_; ++c) {
      const float* p0 = &heights_[static_cast<size_t>(r) * grid_cols_ + c];
      const float* p1 = p0 + grid_cols_;
      const double sx = std::max(std::abs(p0[1] - p0[0]), std::abs(p1[1] - p1[0])) / o.height_cell;
      const double sy = std::max(std::abs(p1[0] - p0[0]), std::abs(p1[1] - p0[1])) / o.height_cell;
      const double s = std::sqrt(sx * sx + sy * sy);
      max_slope_ = std::max(max_slope_, s);
      // A cell can straddle tiles: credit every tile it touches.
      const int tx0 = std::min(static_cast<int>(c * o.height_cell * inv_tile_), tiles_x_ - 1);
      const int tx1 = std::min(static_cast<int>((c + 1) * o.height_cell * inv_tile_), tiles_x_ - 1);
      const int ty0 = std::min(static_cast<int>(r * o.height_cell * inv_tile_), tiles_y_ - 1);
      const int ty1 = std::min(static_cast<int>((r + 1) * o.height_cell * inv_tile_), tiles_y_ - 1);
      const float cell_top = std::max(std::max(p0[0], p0[1]), std::max(p1[0], p1[1]));
      for (int ty = ty0; ty <= ty1; ++ty)
        for (int tx = tx0; tx <= tx1; ++tx) {
          float& t = tiles[static_cast<size_t>(ty) * tiles_x_ + tx];
          t = std::max(t, static_cast<float>(s));
          float& th = tile_heights[static_cast<size_t>(ty) * tiles_x_ + tx];
          th = std::max(th, cell_top);  // bilinear cells never exceed their corners
        }
    }
  slope_tiles_.assign(tiles.size(), 0.0f);
  height_tiles_.assign(tiles.size(), 0.0f);
  const int dilation = 3;
  for (int ty = 0; ty < tiles_y_; ++ty)
    for (int tx = 0; tx < tiles_x_; ++tx) {
      float m = 0, mh = 0;
      for (int dy = -dilation; dy <= dilation; ++dy)
        for (int dx = -dilation; dx <= dilation; ++dx) {
          const int x = tx + dx, y = ty + dy;
          if (x >= 0 && y >= 0 && x < tiles_x_ && y < tiles_y_) {
            m = std::max(m, tiles[static_cast<size_t>(y) * tiles_x_ + x]);
            mh = std::max(mh, tile_heights[static_cast<size_t>(y) * tiles_x_ + x]);
          }
        }
      height_tiles_[static_cast<size_t>(ty) * tiles_x_ + tx] = mh + 1e-6f;
      // Outside the grid the surface is flat (clamped), so edge tiles are enough.
      slope_tiles_[static_cast<size_t>(ty) * tiles_x_ + tx] = m * 1.0001f + 1e-6f;
    }
}

void Scene::build_floor_texture(std::uint64_t seed) {
  Rng rng(seed);
  const SceneOptions& o = options_;
  const int cols = static_cast<int>(std::ceil(o.length / o.texel));
  const int rows = static_cast<int>(std::ceil(o.width / o.texel));
  const double px_per_m = 1.0 / o.texel;
  cv::Mat albedo;  // CV_32FC3, BGR linear albedo

  if (!o.texture_image.empty()) {
    cv::Mat photo = cv::imread(o.texture_image, cv::IMREAD_COLOR);
    if (photo.empty())
      throw std::runtime_error("scene: --texture image " + o.texture_image + " cannot be read");
    cv::resize(photo, photo, cv::Size(cols, rows), 0, 0, cv::INTER_AREA);
    photo.convertTo(albedo, CV_32FC3, 1.0 / 255.0);
    cv::pow(albedo, 2.2, albedo);  // sRGB-ish photo to linear albedo
  } else {
    // Sand with multi-scale value noise (features from 3 mm to 0.4 m).
    cv::Mat lum(rows, cols, CV_32F, cv::Scalar(0));
    const double cells_m[] = {0.4, 0.15, 0.06, 0.025, 0.010, 0.005, 0.0025};
    const double amps[] = {0.25, 0.2, 0.18, 0.16, 0.14, 0.12, 0.1};
    for (int i = 0; i < 7; ++i) add_octave(lum, cells_m[i] * px_per_m, amps[i], rng);
    albedo = cv::Mat(rows, cols, CV_32FC3);
    const cv::Vec3f sand(0.30f, 0.40f, 0.48f);  // BGR
    for (int r = 0; r < rows; ++r) {
      const float* l = lum.ptr<float>(r);
      cv::Vec3f* a = albedo.ptr<cv::Vec3f>(r);
      for (int c = 0; c < cols; ++c) a[c] = sand * std::clamp(1.0f + l[c], 0.15f, 2.0f);
    }
    // Pebbles and stones, log-uniform sizes, dark rims.
    for (int i = 0; i < 14000; ++i) {
      const double rad = rng.log_uniform(0.002, 0.03) * px_per_m;
      const cv::Point2f centre(static_cast<float>(rng.uniform(0, cols)),
                               static_cast<float>(rng.uniform(0, rows)));
      const cv::Size2f axes(static_cast<float>(rad), static_cast<float>(rad * rng.uniform(0.5, 1.0)));
      const double angle = rng.uniform(0, 180);
      const double v = rng.uniform(0.06, 0.75), warm = rng.uniform(-0.1, 0.15);
      const cv::Scalar colour = bgr(v * (1 - warm), v, v * (1 + warm));
      cv::ellipse(albedo, cv::RotatedRect(centre, axes * 2.0f, static_cast<float>(angle)),
                  colour * 0.45, -1, cv::LINE_AA);
      cv::ellipse(albedo, cv::RotatedRect(centre, axes * 1.6f, static_cast<float>(angle)), colour, -1,
                  cv::LINE_AA);
    }
    // Coral colonies: dense polyps in the colony's colour over the mound.
    const cv::Scalar coral_colours[] = {bgr(0.45, 0.30, 0.80), bgr(0.15, 0.40, 0.85),
                                        bgr(0.60, 0.20, 0.55), bgr(0.15, 0.65, 0.75),
                                        bgr(0.25, 0.55, 0.35), bgr(0.55, 0.45, 0.85)};
    for (const Colony& col : colonies_) {
      const cv::Scalar base = coral_colours[rng.next() % 6];
      const double area = kPi * col.radius * col.radius;
      const int polyps = static_cast<int>(area / (kPi * 0.006 * 0.006) * 1.6);
      for (int k = 0; k < polyps; ++k) {
        const double a = rng.uniform(0, 2 * kPi), d = col.radius * std::sqrt(rng.uniform()) * 1.05;
        const cv::Point2f p(static_cast<float>((col.x + d * std::cos(a)) * px_per_m),
                            static_cast<float>((col.y + d * std::sin(a)) * px_per_m));
        const int rad = std::max(1, static_cast<int>(rng.uniform(0.002, 0.008) * px_per_m));
        const double shade = rng.uniform(0.45, 1.25);
        cv::circle(albedo, p, rad + 1, base * (0.25 * shade), -1, cv::LINE_AA);
        cv::circle(albedo, p, rad, base * shade, -1, cv::LINE_AA);
      }
    }
    // Debris: twigs and shell fragments (thin dark or light strokes).
    for (int i = 0; i < 1500; ++i) {
      const cv::Point2f a(static_cast<float>(rng.uniform(0, cols)), static_cast<float>(rng.uniform(0, rows)));
      const double len = rng.uniform(0.01, 0.07) * px_per_m, ang = rng.uniform(0, 2 * kPi);
      const cv::Point2f b(a.x + static_cast<float>(len * std::cos(ang)),
                          a.y + static_cast<float>(len * std::sin(ang)));
      const double v = rng.uniform() < 0.6 ? rng.uniform(0.03, 0.12) : rng.uniform(0.7, 0.95);
      cv::line(albedo, a, b, bgr(v, v, v), 1 + static_cast<int>(rng.uniform() * 3), cv::LINE_AA);
    }
    cv::GaussianBlur(albedo, albedo, cv::Size(0, 0), 0.6);
  }
  cv::Mat level0;
  albedo.convertTo(level0, CV_8UC3, 255.0);
  floor_texture_.build_mips(level0, o.texel);
}

void Scene::build_wall_texture(std::uint64_t seed) {
  Rng rng(seed);
  const SceneOptions& o = options_;
  const double perimeter = 2.0 * (o.length + o.width);
  const int cols = static_cast<int>(std::ceil(perimeter / o.wall_texel));
  const int rows = static_cast<int>(std::ceil(o.depth / o.wall_texel));
  const double px_per_m = 1.0 / o.wall_texel;
  cv::Mat lum(rows, cols, CV_32F, cv::Scalar(0));
  add_octave(lum, 0.3 * px_per_m, 0.15, rng);
  add_octave(lum, 0.05 * px_per_m, 0.08, rng);
  add_octave(lum, 0.01 * px_per_m, 0.06, rng);
  cv::Mat albedo(rows, cols, CV_32FC3);
  const double tile = 0.125, grout = 0.006;
  for (int r = 0; r < rows; ++r) {
    const double v = r * o.wall_texel;  // metres below the water surface
    const float algae = static_cast<float>(std::clamp((v - 0.9) / 0.6, 0.0, 1.0));
    for (int c = 0; c < cols; ++c) {
      const double u = c * o.wall_texel;
      const double fu = std::fmod(u, tile), fv = std::fmod(v, tile);
      const bool is_grout = fu < grout || fv < grout;
      const int tile_id = static_cast<int>(u / tile) * 131 + static_cast<int>(v / tile) * 17;
      const float tile_var = 0.85f + 0.15f * static_cast<float>((tile_id * 2654435761u >> 16) % 100) / 100.0f;
      cv::Vec3f colour = is_grout ? cv::Vec3f(0.25f, 0.28f, 0.27f) : cv::Vec3f(0.70f, 0.62f, 0.50f) * tile_var;
      colour = colour * (1.0f - 0.5f * algae) + cv::Vec3f(0.10f, 0.25f, 0.15f) * (0.5f * algae);
      albedo.at<cv::Vec3f>(r, c) = colour * std::clamp(1.0f + lum.at<float>(r, c), 0.3f, 1.6f);
    }
  }
  // Stains and marks so the walls carry features too.
  for (int i = 0; i < 1200; ++i) {
    const cv::Point p(static_cast<int>(rng.uniform(0, cols)), static_cast<int>(rng.uniform(0, rows)));
    const int rad = static_cast<int>(rng.log_uniform(0.003, 0.03) * px_per_m);
    const double v = rng.uniform(0.05, 0.4);
    cv::circle(albedo, p, rad, bgr(v, v * 1.2, v), -1, cv::LINE_AA);
  }
  cv::Mat level0;
  albedo.convertTo(level0, CV_8UC3, 255.0);
  wall_texture_.build_mips(level0, o.wall_texel);
}

}  // namespace aie::sim
