// Reading keys of an ORB-SLAM3 YAML, with errors that name the file and the key.
#pragma once

#include <opencv2/core.hpp>

#include <cctype>
#include <cmath>
#include <cstdio>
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

// OpenCV's YAML parser (4.6) loops for ever on some malformed files, all of
// them found by fuzz_camera_yaml: a first document that ends before the file
// does ('%YAML:1.\n----e\n----\n'), or a line at the margin that is neither a
// key nor a document marker ('---fx: a"\n--B-S"\n'). Patching each input as
// it was found did not end it, so the file is held to the shape every camera
// file has before OpenCV reads it: text, one document, every line at the
// margin a 'key: value', a comment or a marker alone on its line, and indented
// lines (an !!opencv-matrix's fields, a list's continuation) only under a key.
// What is refused names its line.
inline void check_camera_yaml_shape(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const auto refuse = [&](int n, const std::string& why) {
    throw std::runtime_error("camera calibration " + path + ": line " + std::to_string(n) + ": " + why);
  };
  const auto blank = [](const std::string& text) {
    const size_t first = text.find_first_not_of(" \t");
    return first == std::string::npos || text[first] == '#';
  };
  const auto bare_key = [](const std::string& line) -> size_t {  // length of a key at the margin, or 0
    if (line.empty()) return 0;
    const unsigned char c0 = static_cast<unsigned char>(line[0]);
    if (c0 == '"' || c0 == '\'') {
      const size_t close = line.find(line[0], 1);
      return close == std::string::npos ? 0 : close + 1;
    }
    if (!std::isalpha(c0) && c0 != '_') return 0;
    size_t end = 1;
    while (end < line.size() && (std::isalnum(static_cast<unsigned char>(line[end])) || line[end] == '_' ||
                                 line[end] == '.' || line[end] == '-'))
      ++end;
    return end;
  };
  bool started = false, content = false, ended = false;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    for (const char ch : line) {
      const unsigned char c = static_cast<unsigned char>(ch);
      if ((c < 0x20 && c != '\t') || c == 0x7f) {
        char code[8];
        std::snprintf(code, sizeof code, "0x%02x", c);
        refuse(n, std::string("a control character (byte ") + code + "); a camera file is text");
      }
    }
    if (blank(line)) continue;
    if (ended) refuse(n, "a second YAML document (a camera file holds one)");
    const bool marker = line.compare(0, 3, "---") == 0 || line.compare(0, 3, "...") == 0;
    if (marker) {
      if (!blank(line.substr(3)))
        refuse(n, "more after the document marker '" + line.substr(0, 3) + "' (it stands alone on its line)");
      if (started && !content) refuse(n, "a second document marker before the first key");
      ended = content || line[0] == '.';
      started = true;
      continue;
    }
    if (line[0] == '%') {
      if (content) refuse(n, "a YAML directive after the first key");
      continue;
    }
    if (line[0] == ' ' || line[0] == '\t') {
      const size_t first = line.find_first_not_of(" \t");
      if (!content) refuse(n, "an indented line before the first key");
      if (line[first] == '-' && (first + 1 >= line.size() || !(std::isdigit(static_cast<unsigned char>(line[first + 1])) ||
                                                             line[first + 1] == '.')))
        refuse(n, "a YAML block list item; a camera file's lists are written [a, b, c]");
      continue;
    }
    const size_t key = bare_key(line);
    if (key == 0 || key >= line.size() || line[key] != ':' ||
        (key + 1 < line.size() && line[key + 1] != ' ' && line[key + 1] != '\t'))
      refuse(n, "not a YAML key (as 'Camera.fx: 500')");
    content = true;
  }
}

// Opens path as YAML, or throws saying why not.
inline cv::FileStorage open_yaml(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw std::runtime_error("camera calibration " + path + ": file not found");
  check_camera_yaml_shape(path);
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML))
      throw std::runtime_error("camera calibration " + path + ": cannot be opened as YAML");
  } catch (const cv::Exception& e) {
    throw std::runtime_error("camera calibration " + path + ": not valid YAML (" + e.msg + ")");
  } catch (const std::runtime_error&) {
    throw;  // ours, naming the file
  } catch (const std::exception& e) {
    // OpenCV's parser also lets the standard library's errors out (a fuzzed
    // file made it throw std::length_error).
    throw std::runtime_error("camera calibration " + path + ": not valid YAML (" + e.what() + ")");
  }
  // OpenCV asserts (cv::Exception) on a key looked up in anything but a map.
  if (!fs.root().isMap())
    throw std::runtime_error("camera calibration " + path + ": not a YAML map of keys (as 'Camera.fx: 500')");
  return fs;
}

}  // namespace aie::camera::detail
