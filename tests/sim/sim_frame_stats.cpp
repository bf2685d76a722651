// Frame statistics for comparing the simulator's frames with other footage
// (docs/experiments/2026-12-22-classifier-codec.md): brightness, contrast,
// block contrast (and with the noise taken out: block_signal), dark channel,
// black level, noise, colour, blockiness,
// as 10th / 50th / 90th percentiles over the frames, optionally after a
// transformation (JPEG, a video codec round trip, black removed, a tint, a
// lift, noise, blur) and writing the frames for `aie classify`. Measurement
// only: it is not a test and trains nothing.
//
//   sim_frame_stats --video seq/video.mp4 --labels seq/labels.txt --class lowlight --step 4
//   sim_frame_stats --dir data/cls/lowlight --codec avc1 --write out/lowlight
//   sim_frame_stats --dir data/cls/lowlight_turbid --per-frame lowlight_turbid.csv
#include <algorithm>
#include <cmath>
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
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "aie/metrics/metrics.hpp"

namespace fs = std::filesystem;
namespace po = boost::program_options;

namespace {

constexpr int kStats = 15;
const char* const kNames[kStats] = {"mean_luma",  "rms_contrast", "block_contrast", "dark_channel", "p1_luma",
                                    "p50_luma",   "noise",        "b_share",        "g_share",      "r_share",
                                    "saturation", "blockiness",   "floor_slope",    "floor_spread",
                                    "block_signal"};

double quantile(std::vector<float> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

std::vector<float> values(const cv::Mat& m) {
  std::vector<float> v;
  m.reshape(1, 1).convertTo(v, CV_32F);
  return v;
}

std::vector<double> measure(const cv::Mat& bgr) {
  std::vector<double> s(kStats, 0.0);
  cv::Mat grey, g;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(g, CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(g, mean, sd);
  s[0] = mean[0];
  s[1] = sd[0] / std::max(1e-6, mean[0]);
  s[2] = aie::metrics::block_contrast(bgr);  // median 32x32 block std / mean, as the host sends the fusion
  // Median 15 px dark channel over the 95th percentile of the brightest channel: the veil.
  std::vector<cv::Mat> ch;
  cv::split(bgr, ch);
  const cv::Mat lo = cv::min(cv::min(ch[0], ch[1]), ch[2]), hi = cv::max(cv::max(ch[0], ch[1]), ch[2]);
  cv::Mat dark;
  cv::erode(lo, dark, cv::getStructuringElement(cv::MORPH_RECT, {15, 15}));
  s[3] = quantile(values(dark), 0.5) / std::max(1.0, quantile(values(hi), 0.95));
  const std::vector<float> luma = values(g);
  s[4] = quantile(luma, 0.01);
  s[5] = quantile(luma, 0.5);
  s[6] = aie::metrics::noise_sigma(grey);  // the estimate the host sends the fusion
  const cv::Scalar c = cv::mean(bgr);
  const double total = c[0] + c[1] + c[2] + 1e-6;
  for (int i = 0; i < 3; ++i) s[7 + i] = c[i] / total;
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  s[10] = cv::mean(hsv)[1] / 255.0;
  // Mean step across 8 px column boundaries over the mean step elsewhere (1: no blocks).
  double on = 0, off = 0;
  long n_on = 0, n_off = 0;
  for (int y = 0; y < g.rows; ++y) {
    const float* p = g.ptr<float>(y);
    for (int x = 1; x < g.cols; ++x) {
      const double d = std::abs(p[x] - p[x - 1]);
      if (x % 8 == 0) {
        on += d;
        ++n_on;
      } else {
        off += d;
        ++n_off;
      }
    }
  }
  s[11] = (on / std::max(1L, n_on)) / std::max(1e-6, off / std::max(1L, n_off));
  // The floor of the luma (5% quantile) in 32x32 blocks: a veil rises with
  // range (towards the top of an oblique view) and differs between near and
  // far blocks, a pedestal lifts every block alike. floor_slope: the top
  // third's median block floor minus the bottom third's, over the frame's
  // mean; floor_spread: the blocks' 90th minus 10th percentile floor, over
  // the mean.
  std::vector<float> top, bottom, all;
  for (int y = 0; y + 32 <= g.rows; y += 32)
    for (int x = 0; x + 32 <= g.cols; x += 32) {
      const float f = static_cast<float>(quantile(values(g(cv::Rect(x, y, 32, 32)).clone()), 0.05));
      all.push_back(f);
      if (y + 32 <= g.rows / 3) top.push_back(f);
      if (y >= 2 * g.rows / 3) bottom.push_back(f);
    }
  const double norm = std::max(1.0, mean[0]);
  s[12] = (quantile(top, 0.5) - quantile(bottom, 0.5)) / norm;
  s[13] = (quantile(all, 0.9) - quantile(all, 0.1)) / norm;
  // block_contrast with the sensor's noise taken out of each block's
  // variance (the noise column's sigma): the scene's own block contrast,
  // which a veil divides by 1/t, where the noise is added after the veil.
  std::vector<float> signal;
  for (int y = 0; y + 32 <= g.rows; y += 32)
    for (int x = 0; x + 32 <= g.cols; x += 32) {
      cv::Scalar bm, bs;
      cv::meanStdDev(g(cv::Rect(x, y, 32, 32)), bm, bs);
      if (bm[0] < 1.0) continue;
      signal.push_back(static_cast<float>(std::sqrt(std::max(0.0, bs[0] * bs[0] - s[6] * s[6])) / bm[0]));
    }
  s[14] = quantile(signal, 0.5);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string video, dir, labels, cls, codec, write_dir, per_frame;
  int step = 1, jpeg = 0, lift = 0;
  double sub_black = -1, gain = 1, noise = 0, blur = 0;
  std::vector<double> tint;
  po::options_description desc("sim_frame_stats: statistics of frames, optionally transformed");
  desc.add_options()("help,h", "this help")("video", po::value(&video), "a video file")(
      "dir", po::value(&dir), "a folder of images (searched recursively)")(
      "labels", po::value(&labels), "with --video: a labels.txt (timestamp class ...) per frame")(
      "class", po::value(&cls), "with --labels: only frames of this class")(
      "step", po::value(&step)->default_value(1), "every Nth frame")(
      "sub-black", po::value(&sub_black), "subtract this quantile of the luma from every channel, rescale")(
      "lift", po::value(&lift)->default_value(0), "lift black by this many grey levels")(
      "tint", po::value(&tint)->multitoken(), "per-channel gains B G R")(
      "gain", po::value(&gain)->default_value(1.0), "gain on all channels")(
      "blur", po::value(&blur)->default_value(0.0), "Gaussian blur sigma, px")(
      "noise", po::value(&noise)->default_value(0.0), "Gaussian noise sigma added, grey levels")(
      "jpeg", po::value(&jpeg)->default_value(0), "JPEG round trip at this quality (0: none)")(
      "codec", po::value(&codec), "video round trip with this FourCC through cv::VideoWriter (avc1, mp4v)")(
      "write", po::value(&write_dir), "write the (transformed) frames as PNG here")(
      "per-frame", po::value(&per_frame), "also write every frame's statistics to this CSV");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, desc), vm);
    po::notify(vm);
  } catch (const std::exception& e) {
    std::cerr << "sim_frame_stats: " << e.what() << "\n";
    return 2;
  }
  if (vm.count("help") || (video.empty() == dir.empty())) {
    std::cout << desc << "\n(give --video or --dir)\n";
    return vm.count("help") ? 0 : 2;
  }
  if (!tint.empty() && tint.size() != 3) {
    std::cerr << "sim_frame_stats: --tint needs three gains (B G R)\n";
    return 2;
  }
  if (tint.empty()) tint = {1, 1, 1};
  step = std::max(1, step);

  std::vector<cv::Mat> frames;
  if (!video.empty()) {
    std::vector<std::string> frame_class;
    if (!labels.empty()) {
      std::ifstream in(labels);
      for (std::string line; std::getline(in, line);) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream is(line);
        double t;
        std::string c;
        is >> t >> c;
        frame_class.push_back(c);
      }
    }
    cv::VideoCapture cap(video);
    cv::Mat f;
    for (size_t i = 0; cap.read(f); ++i) {
      const bool wanted = cls.empty() || (i < frame_class.size() && frame_class[i] == cls);
      if (i % static_cast<size_t>(step) == 0 && wanted) frames.push_back(f.clone());
    }
  } else {
    std::vector<fs::path> files;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      const auto ext = e.path().extension().string();
      if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (size_t i = 0; i < files.size(); i += static_cast<size_t>(step)) {
      cv::Mat f = cv::imread(files[i].string(), cv::IMREAD_COLOR);
      if (!f.empty()) frames.push_back(f);
    }
  }
  if (frames.empty()) {
    std::cerr << "sim_frame_stats: no frames\n";
    return 1;
  }

  cv::RNG rng(7);
  for (auto& f : frames) {
    cv::Mat x;
    f.convertTo(x, CV_32FC3);
    if (sub_black >= 0) {
      cv::Mat grey;
      cv::cvtColor(f, grey, cv::COLOR_BGR2GRAY);
      const double b = quantile(values(grey), sub_black);
      x = (x - cv::Scalar::all(b)) * (255.0 / std::max(1.0, 255.0 - b));
    }
    if (lift > 0) x = x * ((255.0 - lift) / 255.0) + cv::Scalar::all(lift);
    x = x.mul(cv::Scalar(tint[0] * gain, tint[1] * gain, tint[2] * gain));
    if (blur > 0) cv::GaussianBlur(x, x, {0, 0}, blur);
    if (noise > 0) {
      cv::Mat n(x.size(), CV_32FC3);
      rng.fill(n, cv::RNG::NORMAL, 0, noise);
      x += n;
    }
    x.convertTo(f, CV_8UC3);
    if (jpeg > 0) {
      std::vector<uchar> buf;
      cv::imencode(".jpg", f, buf, {cv::IMWRITE_JPEG_QUALITY, jpeg});
      f = cv::imdecode(buf, cv::IMREAD_COLOR);
    }
  }
  if (!codec.empty()) {
    if (codec.size() != 4) {
      std::cerr << "sim_frame_stats: --codec needs a FourCC\n";
      return 2;
    }
    const fs::path tmp = fs::temp_directory_path() / ("sim_frame_stats_" + codec + ".mp4");
    cv::VideoWriter w(tmp.string(), cv::VideoWriter::fourcc(codec[0], codec[1], codec[2], codec[3]), 20,
                      frames[0].size());
    if (!w.isOpened()) {
      std::cerr << "sim_frame_stats: OpenCV cannot write " << codec << "\n";
      return 1;
    }
    for (const auto& f : frames) w.write(f);
    w.release();
    std::printf("%s: %.1f KB per frame\n", codec.c_str(),
                static_cast<double>(fs::file_size(tmp)) / 1024.0 / static_cast<double>(frames.size()));
    cv::VideoCapture back(tmp.string());
    std::vector<cv::Mat> decoded;
    for (cv::Mat f; back.read(f);) decoded.push_back(f.clone());
    fs::remove(tmp);
    frames = decoded;
  }
  if (!write_dir.empty()) {
    fs::create_directories(write_dir);
    for (size_t i = 0; i < frames.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof(name), "%06zu.png", i);
      cv::imwrite((fs::path(write_dir) / name).string(), frames[i]);
    }
  }
  std::vector<std::vector<float>> per_stat(kStats);
  std::ofstream rows;
  if (!per_frame.empty()) {
    rows.open(per_frame);
    if (!rows) {
      std::fprintf(stderr, "sim_frame_stats: cannot write %s\n", per_frame.c_str());
      return 1;
    }
    rows << "frame";
    for (int k = 0; k < kStats; ++k) rows << ',' << kNames[k];
    rows << '\n';
  }
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto s = measure(frames[i]);
    for (int k = 0; k < kStats; ++k) per_stat[k].push_back(static_cast<float>(s[k]));
    if (rows.is_open()) {
      rows << i;
      for (int k = 0; k < kStats; ++k) rows << ',' << s[k];
      rows << '\n';
    }
  }
  if (rows.is_open()) {
    rows.close();
    if (!rows) {
      std::fprintf(stderr, "sim_frame_stats: writing %s failed\n", per_frame.c_str());
      return 1;
    }
  }
  std::printf("%zu frames: p10 p50 p90\n", frames.size());
  for (int k = 0; k < kStats; ++k)
    std::printf("%-15s %9.3f %9.3f %9.3f\n", kNames[k], quantile(per_stat[k], 0.1), quantile(per_stat[k], 0.5),
                quantile(per_stat[k], 0.9));
  return 0;
}
