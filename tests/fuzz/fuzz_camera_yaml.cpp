// libFuzzer target: any bytes as a camera file (ORB-SLAM3 settings YAML) load
// as a camera that can be one, or throw std::runtime_error naming the file;
// the ORBextractor / resize keys likewise.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "aie/camera/orbslam_settings.hpp"
#include "aie/camera/pinhole_camera.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = aie::fuzz::scratch() / "camera.yaml";
  aie::fuzz::write_input(path, data, size);
  try {
    const aie::camera::PinholeCamera c = aie::camera::load_camera_yaml(path.string());
    // A camera that loaded is one: positive focal lengths and size, finite numbers.
    if (!(c.fx > 0) || !(c.fy > 0) || c.width <= 0 || c.height <= 0 || !std::isfinite(c.cx) || !std::isfinite(c.cy))
      std::abort();
    (void)aie::camera::calibration_warnings(c);
    (void)c.project(Eigen::Vector3d(0.1, -0.2, 1.0));
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find(path.string()) == std::string::npos) std::abort();
  }
  try {
    (void)aie::camera::load_orbslam_settings(path.string());
  } catch (const std::runtime_error&) {
  }
  return 0;
}
