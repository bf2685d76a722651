#include "aie/camera/orbslam_settings.hpp"

#include "yaml_keys.hpp"

#include <sstream>

namespace aie::camera {

namespace {

using detail::where;

std::string range_text(double lo, double hi) {
  std::ostringstream o;
  o << lo << "-" << hi;
  return o.str();
}

std::optional<int> read_int(const cv::FileStorage& fs, const std::string& path, const char* key, int lo, int hi) {
  double v = 0;
  if (!detail::read_number(fs, path, key, v)) return std::nullopt;
  if (v != std::floor(v)) throw std::runtime_error(where(path, key) + " must be an integer");
  if (v < lo || v > hi) {
    std::ostringstream o;
    o << where(path, key) << " is " << v << "; it must be in " << range_text(lo, hi);
    throw std::runtime_error(o.str());
  }
  return static_cast<int>(v);
}

}  // namespace

bool OrbSlamSettings::resizes(const PinholeCamera& cam) const {
  return (new_width && *new_width != cam.width) || (new_height && *new_height != cam.height);
}

PinholeCamera OrbSlamSettings::tracking_camera(const PinholeCamera& cam) const {
  return resizes(cam) ? resized_camera(cam, new_width.value_or(cam.width), new_height.value_or(cam.height)) : cam;
}

OrbSlamSettings load_orbslam_settings(const std::string& path) {
  const cv::FileStorage fs = detail::open_yaml(path);
  const OrbSettingLimits& lim = kOrbSettingLimits;
  OrbSlamSettings s;
  s.orb.features = read_int(fs, path, "ORBextractor.nFeatures", lim.min_features, lim.max_features);
  s.orb.levels = read_int(fs, path, "ORBextractor.nLevels", lim.min_levels, lim.max_levels);
  s.orb.ini_fast = read_int(fs, path, "ORBextractor.iniThFAST", lim.min_fast, lim.max_fast);
  s.orb.min_fast = read_int(fs, path, "ORBextractor.minThFAST", lim.min_fast, lim.max_fast);
  double scale = 0;
  if (detail::read_number(fs, path, "ORBextractor.scaleFactor", scale)) {
    if (scale < lim.min_scale_factor || scale > lim.max_scale_factor) {
      std::ostringstream o;
      o << where(path, "ORBextractor.scaleFactor") << " is " << scale << "; it must be in "
        << range_text(lim.min_scale_factor, lim.max_scale_factor);
      throw std::runtime_error(o.str());
    }
    s.orb.scale_factor = scale;
  }
  if (s.orb.ini_fast && s.orb.min_fast && *s.orb.min_fast > *s.orb.ini_fast)
    throw std::runtime_error(where(path, "ORBextractor.minThFAST") + " must not exceed ORBextractor.iniThFAST");
  s.new_width = read_int(fs, path, "Camera.newWidth", 16, 16384);
  s.new_height = read_int(fs, path, "Camera.newHeight", 16, 16384);
  return s;
}

PinholeCamera resized_camera(const PinholeCamera& cam, int width, int height) {
  if (width < 1 || height < 1 || cam.width < 1 || cam.height < 1)
    throw std::invalid_argument("resized_camera: sizes must be at least 1 px");
  const double sx = static_cast<double>(width) / cam.width, sy = static_cast<double>(height) / cam.height;
  PinholeCamera c = cam;
  c.width = width;
  c.height = height;
  c.fx = cam.fx * sx;
  c.fy = cam.fy * sy;
  c.cx = (cam.cx + 0.5) * sx - 0.5;
  c.cy = (cam.cy + 0.5) * sy - 0.5;
  return c;
}

}  // namespace aie::camera
