// Reading image sequences: a TUM RGB-D style folder, EuRoC ASL, a plain image
// folder (with a given fps) or a video file, behind one interface.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aie/camera/pinhole_camera.hpp"
#include "aie/eval/trajectory.hpp"

namespace aie::dataset {

enum class Format { automatic, tum, euroc, image_folder, video };
const char* format_name(Format f);
Format parse_format(const std::string& name);  // auto | tum | euroc | images | video

struct Frame {
  cv::Mat image;        // as read (8-bit BGR by default)
  double timestamp = 0; // s
  int index = 0;        // position in the sequence (counts skipped frames too)
  std::string path;     // image file, or "video.mp4#123" for a video frame
};

// A frame that could not be read: missing file, corrupt image, wrong size.
struct FrameIssue {
  int index = 0;
  std::string path;
  std::string reason;
};

struct OpenOptions {
  Format format = Format::automatic;
  double fps = 0;              // required for image folders without camera.yaml; overrides a video's
  bool skip_bad_frames = true; // false: a bad frame throws std::runtime_error naming its path
  int imread_flags = cv::IMREAD_COLOR;
  std::string camera_yaml;     // overrides the folder's camera.yaml
  // Called for every skipped frame; default: a warning line on stderr.
  std::function<void(const FrameIssue&)> on_issue;
};

class SequenceReader {
 public:
  virtual ~SequenceReader() = default;
  // Next readable frame; false at the end. Bad frames are skipped (and
  // reported) or throw, as OpenOptions says.
  virtual bool next(Frame& frame) = 0;
  // Number of frames listed (video: as the container says, may be approximate).
  virtual size_t size() const = 0;

  Format format() const { return format_; }
  const std::string& path() const { return path_; }
  double fps() const { return fps_; }  // nominal; 0 when unknown
  const std::vector<FrameIssue>& issues() const { return issues_; }

  // Ground truth of the sequence, if the folder has one (TUM groundtruth.txt,
  // EuRoC state_groundtruth_estimate0/data.csv).
  bool has_groundtruth() const { return !groundtruth_path_.empty(); }
  const std::string& groundtruth_path() const { return groundtruth_path_; }
  eval::Trajectory groundtruth() const;  // throws when there is none
  // Calibration from camera.yaml (ORB-SLAM3 style) next to the data, if any.
  const std::optional<camera::PinholeCamera>& camera() const { return camera_; }
  // The file camera() was read from; empty without one.
  const std::string& camera_path() const { return camera_path_; }

  // Every frame from now on, the first included, must be width x height, the
  // size the camera in `reference` (a file) calibrates: a frame of another
  // size is a bad frame, reported and skipped like a corrupt one. Without
  // this, the first readable frame's size is the one the others must have.
  void expect_frame_size(int width, int height, const std::string& reference);

 protected:
  SequenceReader(Format format, std::string path, const OpenOptions& options)
      : format_(format), path_(std::move(path)), options_(options) {}
  // Records a bad frame; throws if bad frames are fatal.
  void report(const FrameIssue& issue);
  // Empty when the image has the size frames must have, else why not.
  std::string size_problem(const cv::Mat& image);

  Format format_;
  std::string path_;
  OpenOptions options_;
  double fps_ = 0;
  std::vector<FrameIssue> issues_;
  std::string groundtruth_path_;
  std::optional<camera::PinholeCamera> camera_;
  std::string camera_path_;
  cv::Size expected_size_;       // 0 x 0 until known
  std::string size_reference_;   // the camera file; empty: the first frame
};

// One frame a TUM rgb.txt lists: its time and its image file (joined to the folder).
struct ListedFrame {
  double timestamp = 0;
  std::string path;
};

// The frames of a TUM folder's rgb.txt, as open_sequence reads them, for tools
// that load the images themselves. Throws std::runtime_error naming the file and
// line for a malformed line or a timestamp that does not increase, and for a
// list without frames.
std::vector<ListedFrame> read_tum_list(const std::string& dir);

// Opens a sequence, detecting the format (unless options.format says it):
// a folder with rgb.txt -> TUM; with mav0/ (or cam0/data.csv, or data.csv +
// data/) -> EuRoC; a folder of images -> image folder; a file -> video.
// Throws std::runtime_error naming the path (and line) for anything unusable,
// timestamps that do not increase from one frame to the next included.
std::unique_ptr<SequenceReader> open_sequence(const std::string& path, const OpenOptions& options = {});

// The image files (png, jpg, jpeg, bmp, tif, tiff, ppm, pgm; any case) of a
// folder, sorted by path, descending into subfolders when `recursive`; a file
// is returned as itself. Throws std::runtime_error naming a missing path.
std::vector<std::string> list_image_files(const std::string& path, bool recursive = false);

}  // namespace aie::dataset
