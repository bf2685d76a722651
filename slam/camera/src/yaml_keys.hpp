// Reading keys of an ORB-SLAM3 YAML, with errors that name the file and the key.
#pragma once

#include <opencv2/core.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <sys/stat.h>

namespace aie::camera::detail {

inline std::string where(const std::string& path, const std::string& key) {
  return "camera calibration " + path + ": key '" + key + "'";
}

// Reads a number into out; false when the key is absent.
inline bool read_number(const cv::FileStorage& fs, const std::string& path, const std::string& key, double& out) {
  const cv::FileNode node = fs[key];
  if (node.empty() || node.isNone()) return false;
  if (!node.isReal() && !node.isInt()) throw std::runtime_error(where(path, key) + " is not a number");
  out = static_cast<double>(node);
  if (!std::isfinite(out)) throw std::runtime_error(where(path, key) + " is not finite");
  return true;
}

// Opens path as YAML, or throws saying why not.
inline cv::FileStorage open_yaml(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw std::runtime_error("camera calibration " + path + ": file not found");
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML))
      throw std::runtime_error("camera calibration " + path + ": cannot be opened as YAML");
  } catch (const cv::Exception& e) {
    throw std::runtime_error("camera calibration " + path + ": not valid YAML (" + e.msg + ")");
  }
  // OpenCV asserts (cv::Exception) on a key looked up in anything but a map.
  if (!fs.root().isMap())
    throw std::runtime_error("camera calibration " + path + ": not a YAML map of keys (as 'Camera.fx: 500')");
  return fs;
}

}  // namespace aie::camera::detail
