// A sequence played backwards, as a TUM folder: the same renders seen along
// the reversed trajectory (another start, the loop the other way round), so
// a benchmark folder of N independent sequences measures 2N trajectories.
// The frames are decoded once and written as lossless PNG; frame k of the
// output is frame n-1-k of the input at time k / fps, and groundtruth.txt and
// labels.txt are reversed with it. Measurement only: it is not a test.
//
//   reverse_sequence --sequence ../shared/data/sequences/I_normal --out rev/I_normal
//   aie benchmark --sequences rev --missions baseline,default --runs 3 --out bench_rev
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <boost/program_options.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

namespace fs = std::filesystem;
namespace po = boost::program_options;

namespace {

struct Fail : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The non-comment lines of a text file, each split into its first field (a
// timestamp) and the rest.
std::vector<std::pair<std::string, std::string>> timed_lines(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw Fail(file.string() + ": cannot read");
  std::vector<std::pair<std::string, std::string>> out;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || line[0] == '#') continue;
    const size_t space = line.find_first_of(" \t,");
    if (space == std::string::npos) throw Fail(file.string() + ":" + std::to_string(number) + ": no field after the timestamp");
    out.emplace_back(line.substr(0, space), line.substr(space));
  }
  return out;
}

std::string time_text(size_t k, double fps) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6f", static_cast<double>(k) / fps);
  return text;
}

// Writes `lines` in reverse order, the k-th at time k / fps, after `header`.
void write_reversed(const fs::path& file, const std::string& header,
                    const std::vector<std::pair<std::string, std::string>>& lines, double fps) {
  std::ofstream out(file);
  out << header;
  for (size_t k = 0; k < lines.size(); ++k) out << time_text(k, fps) << lines[lines.size() - 1 - k].second << '\n';
  out.close();
  if (!out) throw Fail(file.string() + ": write failed");
}

// The frames of a video, or of a TUM folder's rgb.txt, in their order.
std::vector<cv::Mat> read_frames(const fs::path& sequence) {
  std::vector<cv::Mat> frames;
  if (fs::exists(sequence / "rgb.txt")) {
    for (const auto& [time, rest] : timed_lines(sequence / "rgb.txt")) {
      std::istringstream fields(rest);
      std::string name;
      fields >> name;
      cv::Mat image = cv::imread((sequence / name).string(), cv::IMREAD_UNCHANGED);
      if (image.empty()) throw Fail((sequence / name).string() + ": not a readable image");
      frames.push_back(image);
    }
    return frames;
  }
  for (const char* name : {"video.mp4", "video.avi", "video.mkv", "video.mov"}) {
    if (!fs::exists(sequence / name)) continue;
    cv::VideoCapture video((sequence / name).string());
    if (!video.isOpened()) throw Fail((sequence / name).string() + ": cannot open the video");
    cv::Mat frame;
    while (video.read(frame)) frames.push_back(frame.clone());
    return frames;
  }
  throw Fail(sequence.string() + ": neither rgb.txt nor video.mp4 / .avi / .mkv / .mov");
}

std::string header_of(const fs::path& file) {
  std::ifstream in(file);
  std::string line, header;
  while (std::getline(in, line) && !line.empty() && line[0] == '#') header += line + '\n';
  return header;
}

}  // namespace

int main(int argc, char** argv) {
  std::string sequence_arg, out_arg;
  double fps = 20;
  po::options_description options("reverse_sequence");
  options.add_options()("help,h", "show this help")(
      "sequence", po::value(&sequence_arg)->required(),
      "sequence folder: rgb.txt or video.mp4, groundtruth.txt, camera.yaml (labels.txt if present)")(
      "out", po::value(&out_arg)->required(), "output folder (created; must not exist)")(
      "fps", po::value(&fps)->default_value(20), "frame rate of the output's timestamps");
  try {
    po::variables_map vm;
    po::store(po::parse_command_line(argc, argv, options), vm);
    if (vm.count("help")) {
      std::cout << options << '\n';
      return 0;
    }
    po::notify(vm);
    if (!(fps > 0)) throw Fail("--fps must be positive");
    const fs::path sequence(sequence_arg), out(out_arg);
    if (fs::exists(out)) throw Fail(out.string() + ": exists; give a new folder");
    const auto truth = timed_lines(sequence / "groundtruth.txt");
    const std::vector<cv::Mat> frames = read_frames(sequence);
    if (frames.size() != truth.size())
      throw Fail(sequence.string() + ": " + std::to_string(frames.size()) + " frames but " +
                 std::to_string(truth.size()) + " ground-truth poses; the reversal pairs them one to one");
    fs::create_directories(out / "rgb");
    std::ofstream rgb(out / "rgb.txt");
    rgb << "# timestamp filename (" << sequence.filename().string() << " played backwards)\n";
    for (size_t k = 0; k < frames.size(); ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "rgb/%06zu.png", k);
      if (!cv::imwrite((out / name).string(), frames[frames.size() - 1 - k], {cv::IMWRITE_PNG_COMPRESSION, 1}))
        throw Fail((out / name).string() + ": write failed");
      rgb << time_text(k, fps) << ' ' << name << '\n';
    }
    rgb.close();
    if (!rgb) throw Fail((out / "rgb.txt").string() + ": write failed");
    write_reversed(out / "groundtruth.txt", header_of(sequence / "groundtruth.txt"), truth, fps);
    if (fs::exists(sequence / "labels.txt")) {
      const auto labels = timed_lines(sequence / "labels.txt");
      if (labels.size() != frames.size())
        throw Fail((sequence / "labels.txt").string() + ": " + std::to_string(labels.size()) + " labels for " +
                   std::to_string(frames.size()) + " frames");
      write_reversed(out / "labels.txt", header_of(sequence / "labels.txt"), labels, fps);
    }
    fs::copy_file(sequence / "camera.yaml", out / "camera.yaml");
    std::cout << out.string() << ": " << frames.size() << " frames, played backwards\n";
    return 0;
  } catch (const po::error& e) {
    std::cerr << "reverse_sequence: " << e.what() << '\n' << options << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "reverse_sequence: " << e.what() << '\n';
    return 1;
  }
}
