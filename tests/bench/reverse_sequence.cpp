// A sequence played backwards, as a TUM folder: the same renders seen along
// the reversed trajectory (another start, the loop the other way round), so
// a benchmark folder of N independent sequences measures 2N trajectories.
// Time is mirrored about the last frame (t' = t_last - t), so frame k of the
// output is frame n-1-k of the input, and the ground truth and labels.txt are
// mirrored with it. The frames are the decoded ones, as lossless PNG, written
// as they are read (nothing held in memory) and listed in reverse. The
// output appears whole or not at all. Measurement only: it is not a test.
//
//   reverse_sequence --sequence ../shared/data/sequences/I_normal --out rev/I_normal
//   aie benchmark --sequences rev --missions baseline,default --runs 3 --out bench_rev
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <boost/program_options.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aie/benchmark/benchmark.hpp"
#include "aie/dataset/sequence.hpp"
#include "aie/eval/trajectory.hpp"

namespace fs = std::filesystem;
namespace po = boost::program_options;

namespace {

struct Fail : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string time_text(double t) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6f", t);
  return text;
}

// labels.txt mirrored about t_last, every field after the timestamp kept
// (the class and the renderer's levels); comment lines stay at the top.
void write_mirrored_labels(const fs::path& in_path, const fs::path& out_path, double t_last) {
  std::ifstream in(in_path);
  if (!in) throw Fail(in_path.string() + ": cannot read");
  std::string header, line;
  std::vector<std::pair<double, std::string>> rows;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      header += line + '\n';
      continue;
    }
    std::istringstream fields(line);
    double t = 0;
    std::string rest;
    if (!(fields >> t) || !std::getline(fields, rest) || rest.find_first_not_of(" \t") == std::string::npos)
      throw Fail(in_path.string() + ":" + std::to_string(number) + ": expected 'timestamp class ...', got '" + line + "'");
    rows.emplace_back(t_last - t, rest);
  }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::ofstream out(out_path);
  out << header;
  for (const auto& [t, rest] : rows) out << time_text(t) << rest << '\n';
  out.close();
  if (!out) throw Fail(out_path.string() + ": write failed");
}

// Writes `sequence` played backwards into `out`; returns the frames written.
size_t reverse(const fs::path& sequence, const fs::path& out) {
  // A sequence as aie benchmark finds one: its rgb.txt folder or its video.
  if (!fs::is_directory(sequence)) throw Fail(sequence.string() + ": not a sequence folder");
  const fs::path folder = fs::absolute(sequence).lexically_normal();
  const fs::path name = folder.has_filename() ? folder.filename() : folder.parent_path().filename();
  const auto found = aie::benchmark::find_sequences(folder.parent_path().string(), {name.string()}).front();
  aie::dataset::OpenOptions options;
  options.skip_bad_frames = false;  // a hole would shift every later frame's time
  options.imread_flags = cv::IMREAD_UNCHANGED;
  const auto reader = aie::dataset::open_sequence(found.dataset, options);
  if (!reader->has_groundtruth()) throw Fail(sequence.string() + ": no groundtruth.txt to play backwards with the frames");
  const aie::eval::Trajectory truth = reader->groundtruth();
  if (reader->camera_path().empty()) throw Fail(sequence.string() + ": no camera.yaml");

  fs::create_directories(out / "rgb");
  std::vector<std::pair<double, std::string>> frames;  // input time, file
  aie::dataset::Frame frame;
  while (reader->next(frame)) {
    char name[32];
    std::snprintf(name, sizeof name, "rgb/%06zu.png", frames.size());
    if (!cv::imwrite((out / name).string(), frame.image, {cv::IMWRITE_PNG_COMPRESSION, 1}))
      throw Fail((out / name).string() + ": write failed");
    frames.emplace_back(frame.timestamp, name);
  }
  if (frames.empty()) throw Fail(sequence.string() + ": no frame");
  const double t_last = frames.back().first;

  std::ofstream rgb(out / "rgb.txt");
  rgb << "# timestamp filename (" << sequence.filename().string() << " played backwards)\n";
  for (auto it = frames.rbegin(); it != frames.rend(); ++it) rgb << time_text(t_last - it->first) << ' ' << it->second << '\n';
  rgb.close();
  if (!rgb) throw Fail((out / "rgb.txt").string() + ": write failed");

  aie::eval::Trajectory mirrored;
  for (auto it = truth.poses.rbegin(); it != truth.poses.rend(); ++it) {
    aie::eval::StampedPose p = *it;
    p.timestamp = t_last - p.timestamp;
    mirrored.poses.push_back(p);
  }
  aie::eval::write_tum(mirrored, (out / "groundtruth.txt").string());
  if (!found.labels.empty()) write_mirrored_labels(found.labels, out / "labels.txt", t_last);
  fs::copy_file(reader->camera_path(), out / "camera.yaml");
  return frames.size();
}

}  // namespace

int main(int argc, char** argv) {
  std::string sequence_arg, out_arg;
  po::options_description options("reverse_sequence");
  options.add_options()("help,h", "show this help")(
      "sequence", po::value(&sequence_arg)->required(),
      "sequence folder, as aie benchmark reads one: rgb.txt or video.mp4 (.avi, .mkv, .mov), "
      "groundtruth.txt, camera.yaml, labels.txt if present")("out", po::value(&out_arg)->required(), "output folder (created; must not exist)");
  fs::path partial;
  try {
    po::variables_map vm;
    po::store(po::parse_command_line(argc, argv, options), vm);
    if (vm.count("help")) {
      std::cout << options << '\n';
      return 0;
    }
    po::notify(vm);
    const fs::path out(out_arg);
    if (fs::exists(out)) throw Fail(out.string() + ": exists; give a new folder");
    partial = out.string() + ".partial";
    fs::remove_all(partial);
    const size_t frames = reverse(fs::path(sequence_arg), partial);
    fs::rename(partial, out);
    std::cout << out.string() << ": " << frames << " frames, played backwards\n";
    return 0;
  } catch (const po::error& e) {
    std::cerr << "reverse_sequence: " << e.what() << '\n' << options << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::error_code ignored;
    if (!partial.empty()) fs::remove_all(partial, ignored);
    std::cerr << "reverse_sequence: " << e.what() << '\n';
    return 1;
  }
}
