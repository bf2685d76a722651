// The parts of an ORB-SLAM3 settings file, besides the calibration, that
// change what the SLAM sees: the ORB extractor (ORBextractor.*) and the
// image size it tracks at (Camera.newWidth / Camera.newHeight). A user's
// ORB-SLAM3 file then configures this system as it configured ORB-SLAM3,
// instead of being half read.
#pragma once

#include "aie/camera/pinhole_camera.hpp"

#include <optional>
#include <string>

namespace aie::camera {

// What a user may set for the ORB extractor, from a settings file or a
// mission's slam {} alike.
struct OrbSettingLimits {
  int min_features = 100, max_features = 20000;
  int min_levels = 1, max_levels = 12;
  double min_scale_factor = 1.05, max_scale_factor = 2.0;
  int min_fast = 1, max_fast = 100;  // iniThFAST and minThFAST, min <= ini
};
inline constexpr OrbSettingLimits kOrbSettingLimits{};

// Unset fields were not in the file.
struct OrbExtractorSettings {
  std::optional<int> features;        // ORBextractor.nFeatures, 100-20000
  std::optional<double> scale_factor; // ORBextractor.scaleFactor, 1.05-2.0
  std::optional<int> levels;          // ORBextractor.nLevels, 1-12
  std::optional<int> ini_fast;        // ORBextractor.iniThFAST, 1-100
  std::optional<int> min_fast;        // ORBextractor.minThFAST, 1-100, at most iniThFAST
};

struct OrbSlamSettings {
  OrbExtractorSettings orb;
  std::optional<int> new_width;   // Camera.newWidth: images are resized to this width
  std::optional<int> new_height;  // Camera.newHeight
  bool resizes(const PinholeCamera& cam) const;
  // The camera the SLAM tracks with: cam resized as above, else cam.
  PinholeCamera tracking_camera(const PinholeCamera& cam) const;
};

// Reads the keys above from an ORB-SLAM3 YAML (the file load_camera_yaml
// reads); every one is optional. Throws std::runtime_error naming the file
// and the key for a value that is not a number, not an integer where one is
// needed, or out of range.
OrbSlamSettings load_orbslam_settings(const std::string& path);

// The camera for images resized from cam's size to width x height
// (cv::resize's pixel-centre mapping: u' = (u + 0.5) * s - 0.5). Distortion
// is in normalised coordinates and does not change. Throws
// std::invalid_argument for a size under 1 px.
PinholeCamera resized_camera(const PinholeCamera& cam, int width, int height);

}  // namespace aie::camera
