#include "aie/dataset/sequence.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace fs = boost::filesystem;

namespace aie::dataset {

namespace {

[[noreturn]] void fail(const std::string& where, const std::string& msg) {
  throw std::runtime_error(where + ": " + msg);
}

bool is_image_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff" ||
         ext == ".ppm" || ext == ".pgm";
}

bool parse_double(const std::string& s, double& out) {
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(out);
}

// The calibration, and in `path` the file it came from (the run reads that
// file's other ORB-SLAM3 settings too).
std::optional<camera::PinholeCamera> find_camera(const fs::path& dir, const OpenOptions& o, std::string& path) {
  if (!o.camera_yaml.empty()) {
    path = o.camera_yaml;
    return camera::load_camera_yaml(o.camera_yaml);
  }
  for (const char* name : {"camera.yaml", "camera.yml"}) {
    const fs::path p = dir / name;
    if (fs::is_regular_file(p)) {
      path = p.string();
      return camera::load_camera_yaml(p.string());
    }
  }
  return std::nullopt;
}

using Entry = ListedFrame;

// TUM, EuRoC and image folders: a list of timestamped image files.
class ListReader : public SequenceReader {
 public:
  ListReader(Format f, const std::string& path, const OpenOptions& o, std::vector<Entry> entries)
      : SequenceReader(f, path, o), entries_(std::move(entries)) {}
  void set_fps(double fps) { fps_ = fps; }
  void set_groundtruth(const std::string& p) { groundtruth_path_ = p; }
  void set_camera(std::optional<camera::PinholeCamera> c, std::string path) {
    camera_ = std::move(c);
    camera_path_ = camera_ ? std::move(path) : std::string();
  }

  size_t size() const override { return entries_.size(); }

  bool next(Frame& frame) override {
    while (cursor_ < entries_.size()) {
      const size_t i = cursor_++;
      const Entry& e = entries_[i];
      const int index = static_cast<int>(i);
      if (!fs::is_regular_file(e.path)) {
        report({index, e.path, "file not found"});
        continue;
      }
      cv::Mat img = cv::imread(e.path, options_.imread_flags);
      if (img.empty()) {
        report({index, e.path, "not a readable image (corrupt or unsupported)"});
        continue;
      }
      if (const std::string problem = size_problem(img); !problem.empty()) {
        report({index, e.path, problem});
        continue;
      }
      frame.image = img;
      frame.timestamp = e.timestamp;
      frame.index = index;
      frame.path = e.path;
      return true;
    }
    return false;
  }

 private:
  std::vector<Entry> entries_;
  size_t cursor_ = 0;
};

class VideoReader : public SequenceReader {
 public:
  VideoReader(const std::string& path, const OpenOptions& o) : SequenceReader(Format::video, path, o) {
    if (!cap_.open(path)) fail(path, "cannot be opened as a video");
    fps_ = o.fps > 0 ? o.fps : cap_.get(cv::CAP_PROP_FPS);
    if (!(fps_ > 0) || !std::isfinite(fps_)) fail(path, "the video has no frame rate; give one (fps option / --fps)");
    const double count = cap_.get(cv::CAP_PROP_FRAME_COUNT);
    count_ = count > 0 && std::isfinite(count) ? static_cast<size_t>(count) : 0;
    camera_ = find_camera(fs::path(path).parent_path(), o, camera_path_);
    // As a TUM folder's: a groundtruth.txt beside the video, on its clock.
    const fs::path gt = fs::path(path).parent_path() / "groundtruth.txt";
    if (fs::is_regular_file(gt)) groundtruth_path_ = gt.string();
  }
  size_t size() const override { return count_; }
  bool next(Frame& frame) override {
    cv::Mat img;
    while (true) {
      if (!cap_.read(img) || img.empty()) return false;
      const std::string problem = size_problem(img);
      if (problem.empty()) break;
      report({index_, path_ + "#" + std::to_string(index_), problem});
      ++index_;
    }
    if (options_.imread_flags == cv::IMREAD_GRAYSCALE && img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
    frame.image = img;
    frame.index = index_;
    frame.timestamp = index_ / fps_;
    frame.path = path_ + "#" + std::to_string(index_);
    ++index_;
    return true;
  }

 private:
  cv::VideoCapture cap_;
  size_t count_ = 0;
  int index_ = 0;
};

}  // namespace

std::vector<ListedFrame> read_tum_list(const std::string& folder) {
  const fs::path dir(folder);
  const fs::path list = dir / "rgb.txt";
  std::ifstream f(list.string());
  if (!f) fail(list.string(), "cannot be opened");
  std::vector<Entry> entries;
  std::string line;
  int previous_line = 0;
  for (int no = 1; std::getline(f, line); ++no) {
    const size_t p = line.find_first_not_of(" \t\r");
    if (p == std::string::npos || line[p] == '#') continue;
    std::istringstream in(line);
    std::string ts, file;
    double t;
    if (!(in >> ts >> file) || !parse_double(ts, t))
      fail(list.string() + ":" + std::to_string(no), "expected 'timestamp filename', got '" + line + "'");
    // The SLAM needs increasing times: a repeated one would stop the run frames later.
    if (!entries.empty() && t <= entries.back().timestamp)
      fail(list.string() + ":" + std::to_string(no),
           "timestamp " + ts + (t == entries.back().timestamp ? " repeats" : " is before") + " the previous frame's (line " +
               std::to_string(previous_line) + ")");
    previous_line = no;
    entries.push_back({t, (dir / file).string()});
  }
  if (entries.empty()) fail(list.string(), "lists no frames");
  return entries;
}

namespace {

std::unique_ptr<SequenceReader> open_tum(const fs::path& dir, const OpenOptions& o) {
  std::vector<Entry> entries = read_tum_list(dir.string());
  auto r = std::make_unique<ListReader>(Format::tum, dir.string(), o, std::move(entries));
  if (fs::is_regular_file(dir / "groundtruth.txt")) r->set_groundtruth((dir / "groundtruth.txt").string());
  std::string cam_path;
  auto cam = find_camera(dir, o, cam_path);
  double fps = o.fps;
  if (fps <= 0 && cam) fps = cam->fps;
  r->set_camera(cam, cam_path);
  r->set_fps(fps);
  return r;
}

// EuRoC: <root>/mav0/cam0/data.csv, or the cam0 folder itself.
std::unique_ptr<SequenceReader> open_euroc(const fs::path& root, const OpenOptions& o) {
  fs::path cam_dir;
  for (const fs::path& c : {root / "mav0" / "cam0", root / "cam0", root})
    if (fs::is_regular_file(c / "data.csv") && fs::is_directory(c / "data")) {
      cam_dir = c;
      break;
    }
  if (cam_dir.empty()) fail(root.string(), "no EuRoC camera folder (mav0/cam0/data.csv and data/)");
  const fs::path csv = cam_dir / "data.csv";
  std::ifstream f(csv.string());
  if (!f) fail(csv.string(), "cannot be opened");
  std::vector<Entry> entries;
  std::string line;
  int previous_line = 0;
  for (int no = 1; std::getline(f, line); ++no) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t p = line.find_first_not_of(" \t");
    if (p == std::string::npos || line[p] == '#') continue;
    const size_t comma = line.find(',');
    double ns;
    if (comma == std::string::npos || !parse_double(line.substr(p, comma - p), ns))
      fail(csv.string() + ":" + std::to_string(no), "expected 'timestamp_ns,filename', got '" + line + "'");
    std::string file = line.substr(comma + 1);
    file.erase(0, file.find_first_not_of(" \t"));
    const double t = ns * 1e-9;
    if (!entries.empty() && t <= entries.back().timestamp)
      fail(csv.string() + ":" + std::to_string(no),
           "timestamp " + line.substr(p, comma - p) + (t == entries.back().timestamp ? " repeats" : " is before") +
               " the previous frame's (line " + std::to_string(previous_line) + ")");
    previous_line = no;
    entries.push_back({t, (cam_dir / "data" / file).string()});
  }
  if (entries.empty()) fail(csv.string(), "lists no frames");
  auto r = std::make_unique<ListReader>(Format::euroc, root.string(), o, std::move(entries));
  for (const fs::path& g : {cam_dir.parent_path() / "state_groundtruth_estimate0" / "data.csv",
                            root / "state_groundtruth_estimate0" / "data.csv"})
    if (fs::is_regular_file(g)) {
      r->set_groundtruth(g.string());
      break;
    }
  std::string cam_path;
  auto cam = find_camera(root, o, cam_path);
  if (!cam) cam = find_camera(cam_dir, o, cam_path);
  r->set_camera(cam, cam_path);
  r->set_fps(o.fps > 0 ? o.fps : (cam ? cam->fps : 20.0));  // EuRoC cameras run at 20 Hz
  return r;
}

std::unique_ptr<SequenceReader> open_image_folder(const fs::path& dir, const OpenOptions& o) {
  const std::vector<std::string> files = list_image_files(dir.string());
  if (files.empty()) fail(dir.string(), "contains no images (png, jpg, bmp, tif, ppm, pgm)");
  std::string cam_path;
  auto cam = find_camera(dir, o, cam_path);
  const double fps = o.fps > 0 ? o.fps : (cam ? cam->fps : 0.0);
  if (!(fps > 0)) fail(dir.string(), "an image folder needs a frame rate (fps option / --fps, or camera.yaml)");
  std::vector<Entry> entries;
  for (size_t i = 0; i < files.size(); ++i) entries.push_back({static_cast<double>(i) / fps, files[i]});
  auto r = std::make_unique<ListReader>(Format::image_folder, dir.string(), o, std::move(entries));
  r->set_camera(cam, cam_path);
  r->set_fps(fps);
  return r;
}

}  // namespace

const char* format_name(Format f) {
  switch (f) {
    case Format::automatic: return "auto";
    case Format::tum: return "tum";
    case Format::euroc: return "euroc";
    case Format::image_folder: return "images";
    case Format::video: return "video";
  }
  return "auto";
}

Format parse_format(const std::string& n) {
  if (n == "auto") return Format::automatic;
  if (n == "tum") return Format::tum;
  if (n == "euroc") return Format::euroc;
  if (n == "images" || n == "image_folder") return Format::image_folder;
  if (n == "video") return Format::video;
  throw std::invalid_argument("unknown sequence format '" + n + "' (known: auto, tum, euroc, images, video)");
}

eval::Trajectory SequenceReader::groundtruth() const {
  if (groundtruth_path_.empty()) throw std::runtime_error(path_ + ": the sequence has no ground truth");
  return eval::read_trajectory(groundtruth_path_);
}

void SequenceReader::expect_frame_size(int width, int height, const std::string& reference) {
  expected_size_ = cv::Size(width, height);
  size_reference_ = reference;
}

std::string SequenceReader::size_problem(const cv::Mat& image) {
  if (expected_size_.area() == 0) expected_size_ = image.size();
  if (image.size() == expected_size_) return "";
  std::ostringstream msg;
  if (size_reference_.empty())
    msg << "size " << image.cols << "x" << image.rows << " differs from the sequence's " << expected_size_.width
        << "x" << expected_size_.height;
  else
    msg << "the frame is " << image.cols << "x" << image.rows << " but " << size_reference_ << " calibrates "
        << expected_size_.width << "x" << expected_size_.height;
  return msg.str();
}

void SequenceReader::report(const FrameIssue& issue) {
  if (!options_.skip_bad_frames)
    throw std::runtime_error(issue.path + ": frame " + std::to_string(issue.index) + ": " + issue.reason);
  issues_.push_back(issue);
  if (options_.on_issue) {
    options_.on_issue(issue);
  } else {
    std::cerr << "warning: skipping frame " << issue.index << " (" << issue.path << "): " << issue.reason << '\n';
  }
}

std::unique_ptr<SequenceReader> open_sequence(const std::string& path, const OpenOptions& o) {
  const fs::path p(path);
  boost::system::error_code ec;
  if (!fs::exists(p, ec)) fail(path, "does not exist");
  Format f = o.format;
  if (f == Format::automatic) {
    if (fs::is_regular_file(p)) {
      f = Format::video;
    } else if (fs::is_regular_file(p / "rgb.txt")) {
      f = Format::tum;
    } else if (fs::is_directory(p / "mav0") || fs::is_regular_file(p / "cam0" / "data.csv") ||
               (fs::is_regular_file(p / "data.csv") && fs::is_directory(p / "data"))) {
      f = Format::euroc;
    } else {
      f = Format::image_folder;
    }
  }
  if (f != Format::video && !fs::is_directory(p)) fail(path, std::string("is not a folder (format ") + format_name(f) + ")");
  switch (f) {
    case Format::tum: return open_tum(p, o);
    case Format::euroc: return open_euroc(p, o);
    case Format::image_folder: return open_image_folder(p, o);
    case Format::video: return std::make_unique<VideoReader>(path, o);
    case Format::automatic: break;
  }
  fail(path, "unknown format");
}

std::vector<std::string> list_image_files(const std::string& path, bool recursive) {
  boost::system::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "no such file or directory");
  if (!fs::is_directory(path, ec)) return {path};
  std::vector<std::string> files;
  auto consider = [&](const fs::directory_entry& e) {
    if (fs::is_regular_file(e.path(), ec) && is_image_file(e.path())) files.push_back(e.path().string());
  };
  if (recursive) {
    for (const auto& e : fs::recursive_directory_iterator(path)) consider(e);
  } else {
    for (const auto& e : fs::directory_iterator(path)) consider(e);
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace aie::dataset
