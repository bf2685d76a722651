// Reading keys of an ORB-SLAM3 YAML, with errors that name the file and the key.
#pragma once

#include <opencv2/core.hpp>

#include <cctype>
#include <cmath>
#include <fstream>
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

// OpenCV's YAML parser (4.6) loops for ever once its first document ends
// before the file does and a '-' follows: after a document marker ('---' or
// '...' at the start of a line) that more than comments follow (a fuzzed
// 21-byte file, '%YAML:1.\n----e\n----\n', hung every command that reads a
// camera), or after a first document that is not a map of keys. A camera
// file is one map of keys, so both are refused, naming the line, before
// OpenCV reads the file.
inline void refuse_a_second_document(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const auto blank = [](const std::string& text) {
    const size_t first = text.find_first_not_of(" \t\r");
    return first == std::string::npos || text[first] == '#';
  };
  bool content = false, ended = false;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const bool marker = line.compare(0, 3, "---") == 0 || line.compare(0, 3, "...") == 0;
    const bool more = marker ? !blank(line.substr(3)) : !blank(line) && line[0] != '%';
    if (ended || (marker && content)) {
      if (ended ? !blank(line) : more)
        throw std::runtime_error("camera calibration " + path + ": line " + std::to_string(n) +
                                 ": a second YAML document (a camera file holds one)");
      ended = true;
      continue;
    }
    if (more && !content) {
      const std::string first = marker ? line.substr(3) : line;
      const char c = first[first.find_first_not_of(" \t")];
      if (!std::isalpha(static_cast<unsigned char>(c)) && c != '_' && c != '"' && c != '\'')
        throw std::runtime_error("camera calibration " + path + ": line " + std::to_string(n) +
                                 ": not a YAML map of keys (as 'Camera.fx: 500')");
    }
    content = content || more;
  }
}

// Opens path as YAML, or throws saying why not.
inline cv::FileStorage open_yaml(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw std::runtime_error("camera calibration " + path + ": file not found");
  refuse_a_second_document(path);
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
