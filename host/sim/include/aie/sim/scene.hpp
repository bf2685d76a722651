// The simulated test pool: a heightfield seabed with coral-like relief inside a
// box of tiled walls, and its albedo textures (mip-mapped for anti-aliasing).
//
// World frame: x along the 3.0 m length, y along the 2.0 m width, z up; the pool
// floor's base plane is z = 0 and the water surface is z = depth (1.5 m).
// The floor surface is exactly z = height(x, y): the bilinear interpolation of a
// regular height grid. Rendering intersects rays with this same function, so
// ground-truth geometry is exact by construction.
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace aie::sim {

struct SceneOptions {
  double length = 3.0;            // m, along x
  double width = 2.0;             // m, along y
  double depth = 1.5;             // m, floor base plane to water surface
  double height_cell = 0.005;     // m, spacing of the height grid
  double texel = 0.00125;         // m, floor texture resolution (finest mip level)
  double wall_texel = 0.0025;     // m, wall texture resolution
  int coral_colonies = 26;        // number of coral-like mounds
  double coral_max_height = 0.22; // m
  std::string texture_image;      // optional photo draped over the floor instead of procedural
};

// A texture with its mip chain; level 0 is the finest. Stored as 8-bit BGR
// (linear albedo * 255), sampled bilinearly / trilinearly.
struct MipTexture {
  std::vector<cv::Mat> levels;  // CV_8UC3
  double texel = 0;             // metres per texel at level 0
  // Trilinear sample at texture coordinates in metres (u along columns, v along
  // rows) with a footprint (metres per pixel). Returns linear albedo in [0, 1].
  cv::Vec3f sample(double u_m, double v_m, double footprint_m) const;
  void build_mips(const cv::Mat& level0, double texel_m);
};

class Scene {
 public:
  Scene(const SceneOptions& options, std::uint64_t seed);

  const SceneOptions& options() const { return options_; }
  // Floor height (m) at (x, y); outside the pool it continues the border value.
  // Inline: the renderer calls it millions of times per frame.
  double height(double x, double y) const {
    const double gx = clamp_to(x * inv_cell_, grid_cols_ - 1.0);
    const double gy = clamp_to(y * inv_cell_, grid_rows_ - 1.0);
    const int c = std::min(static_cast<int>(gx), grid_cols_ - 2);
    const int r = std::min(static_cast<int>(gy), grid_rows_ - 2);
    const double fx = gx - c, fy = gy - r;
    const float* p0 = &heights_[static_cast<size_t>(r) * grid_cols_ + c];
    const float* p1 = p0 + grid_cols_;
    const double top = p0[0] + fx * (p0[1] - p0[0]);
    const double bottom = p1[0] + fx * (p1[1] - p1[0]);
    return top + fy * (bottom - top);
  }
  // Height and its gradient (dh/dx, dh/dy) of the same bilinear surface.
  double height_and_gradient(double x, double y, double& dhdx, double& dhdy) const {
    const double sx = x * inv_cell_, sy = y * inv_cell_;
    const double gx = clamp_to(sx, grid_cols_ - 1.0);
    const double gy = clamp_to(sy, grid_rows_ - 1.0);
    const int c = std::min(static_cast<int>(gx), grid_cols_ - 2);
    const int r = std::min(static_cast<int>(gy), grid_rows_ - 2);
    const double fx = gx - c, fy = gy - r;
    const float* p0 = &heights_[static_cast<size_t>(r) * grid_cols_ + c];
    const float* p1 = p0 + grid_cols_;
    const double h00 = p0[0], h10 = p0[1], h01 = p1[0], h11 = p1[1];
    const double top = h00 + fx * (h10 - h00), bottom = h01 + fx * (h11 - h01);
    // Outside the grid the surface is the clamped border: flat across it.
    const bool inside_x = sx > 0.0 && sx < grid_cols_ - 1.0;
    const bool inside_y = sy > 0.0 && sy < grid_rows_ - 1.0;
    dhdx = inside_x ? ((h10 - h00) * (1 - fy) + (h11 - h01) * fy) * inv_cell_ : 0.0;
    dhdy = inside_y ? (bottom - top) * inv_cell_ : 0.0;
    return top + fy * (bottom - top);
  }
  double max_height() const { return max_height_; }
  // Upper bound on |grad h| over the floor (Lipschitz constant for ray marching).
  double max_slope() const { return max_slope_; }
  // Upper bound on |grad h| within max_step_reach() (horizontally) of (x, y):
  // lets the ray march take long steps over flat sand and short ones near coral.
  double local_slope_bound(double x, double y) const {
    const int tx = std::min(std::max(static_cast<int>(x * inv_tile_), 0), tiles_x_ - 1);
    const int ty = std::min(std::max(static_cast<int>(y * inv_tile_), 0), tiles_y_ - 1);
    return slope_tiles_[static_cast<size_t>(ty) * tiles_x_ + tx];
  }
  // Upper bound on h within max_step_reach() of (x, y).
  double local_height_bound(double x, double y) const {
    const int tx = std::min(std::max(static_cast<int>(x * inv_tile_), 0), tiles_x_ - 1);
    const int ty = std::min(std::max(static_cast<int>(y * inv_tile_), 0), tiles_y_ - 1);
    return height_tiles_[static_cast<size_t>(ty) * tiles_x_ + tx];
  }
  double max_step_reach() const { return step_reach_; }

  const MipTexture& floor_texture() const { return floor_texture_; }
  const MipTexture& wall_texture() const { return wall_texture_; }

 private:
  void build_heights(std::uint64_t seed);
  void build_floor_texture(std::uint64_t seed);
  void build_wall_texture(std::uint64_t seed);

  static double clamp_to(double v, double hi) { return v < 0.0 ? 0.0 : (v > hi ? hi : v); }

  SceneOptions options_;
  double inv_cell_ = 0;
  int grid_cols_ = 0, grid_rows_ = 0;  // height samples along x and y
  std::vector<float> heights_;         // row-major, rows along y
  double max_height_ = 0, max_slope_ = 0;
  double inv_tile_ = 0, step_reach_ = 0;
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<float> slope_tiles_;   // dilated per-tile slope bounds
  std::vector<float> height_tiles_;  // dilated per-tile height bounds
  struct Colony { double x, y, radius, height; };
  std::vector<Colony> colonies_;
  MipTexture floor_texture_, wall_texture_;
};

}  // namespace aie::sim
