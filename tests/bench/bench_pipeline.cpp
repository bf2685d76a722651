// The adaptive front end's time per frame (classifier + assessment + plan +
// enhancers, as aie run's EnhancementChain runs them) for a baseline and a
// candidate mission or model, run interleaved frame by frame in one process,
// so that the machine's load falls on both alike; it prints the candidate's
// time as a ratio of the baseline's (median of the per-round ratios) and the
// peak RSS. The SLAM is left out: its time per frame varies with the map far
// more than the front end costs, and the candidate changes only the front end.
//
//   bench_pipeline --candidate-model my.onnx                 # shipped model against my.onnx
//   bench_pipeline --input seq/video.mp4 --candidate-mission paper --rounds 5
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <boost/program_options.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "aie/host/enhancement_chain.hpp"
#include "aie/host/mission.hpp"
#include "aie/host/plugin_registry.hpp"
#ifdef AIE_HAVE_SIM
#include "aie/sim/simulate.hpp"
#endif

namespace fs = std::filesystem;
namespace po = boost::program_options;

namespace {

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Every `step`th frame of a video, or the images of a folder (its rgb/ when
// it is a TUM-style sequence) in name order.
std::vector<cv::Mat> read_frames(const std::string& input, int frames, int step) {
  std::vector<cv::Mat> out;
  if (fs::is_directory(input)) {
    const fs::path dir = fs::is_directory(fs::path(input) / "rgb") ? fs::path(input) / "rgb" : fs::path(input);
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir)) {
      const auto ext = e.path().extension().string();
      if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (size_t i = 0; i < files.size() && static_cast<int>(out.size()) < frames; i += step) {
      cv::Mat f = cv::imread(files[i].string(), cv::IMREAD_COLOR);
      if (!f.empty()) out.push_back(f);
    }
  } else {
    cv::VideoCapture cap(input);
    if (!cap.isOpened()) throw std::runtime_error("--input " + input + ": neither a folder nor a readable video");
    cv::Mat f;
    for (int i = 0; static_cast<int>(out.size()) < frames && cap.read(f); ++i)
      if (i % step == 0) out.push_back(f.clone());
  }
  if (out.empty()) throw std::runtime_error("--input " + input + ": no frames");
  return out;
}

#ifdef AIE_HAVE_SIM
// Without --input: a simulated run through every water class (the dynamic
// condition), so that every plan the fusion makes is timed.
std::vector<cv::Mat> simulated_frames(int frames) {
  const fs::path dir = fs::temp_directory_path() / ("aie_bench_pipeline_" + std::to_string(frames));
  if (!fs::exists(dir / "rgb.txt")) {
    aie::sim::SimulateOptions o;
    o.out_dir = dir.string();
    o.condition = "dynamic";
    o.trajectory.frames = frames;
    o.seed = 3;
    aie::sim::simulate_sequence(o);
  }
  return read_frames(dir.string(), frames, 1);
}
#endif

void set_model(aie::host::Mission& mission, const std::string& model) {
  if (model.empty()) return;
  if (!mission.config.has_classifier())
    throw std::runtime_error("mission " + mission.path + " has no classifier to give a model to");
  auto* params = mission.config.mutable_classifier()->mutable_params();
  for (auto& p : *params)
    if (p.name() == "model") {
      p.set_text(model);
      return;
    }
  auto* p = params->Add();
  p->set_name("model");
  p->set_text(model);
}

struct Side {
  std::string name;
  std::unique_ptr<aie::host::EnhancementChain> chain;
  std::vector<double> wall, classify, assess, plan, enhance;  // ms, every frame of every round
  std::vector<double> round_ms;                               // mean wall ms of each round
  std::map<std::string, int> chains;                          // plan -> frames
  std::vector<std::string> labels;                            // last round's labels
};

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

}  // namespace

int main(int argc, char** argv) {
  std::string input, baseline_mission = "default", candidate_mission, baseline_model, candidate_model;
  int frames = 60, step = 4, rounds = 3, threads = -1;
  po::options_description desc("bench_pipeline: the front end's time per frame, candidate against baseline");
  desc.add_options()("help,h", "this help")(
      "input", po::value(&input), "a video, a folder of images or a TUM-style sequence (default: simulated)")(
      "frames", po::value(&frames)->default_value(frames), "frames to time per round")(
      "step", po::value(&step)->default_value(step), "take every Nth frame of --input")(
      "rounds", po::value(&rounds)->default_value(rounds), "passes over the frames (the ratio is their median)")(
      "mission", po::value(&baseline_mission)->default_value(baseline_mission), "the baseline's mission")(
      "model", po::value(&baseline_model), "the baseline's classifier model (default: the mission's)")(
      "candidate-mission", po::value(&candidate_mission), "the candidate's mission (default: the baseline's)")(
      "candidate-model", po::value(&candidate_model), "the candidate's classifier model")(
      "threads", po::value(&threads)->default_value(threads), "OpenCV threads (-1: OpenCV's default, as aie run)");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, desc), vm);
    po::notify(vm);
  } catch (const std::exception& e) {
    std::cerr << "bench_pipeline: " << e.what() << "\n";
    return 2;
  }
  if (vm.count("help")) {
    std::cout << desc << "\n";
    return 0;
  }
  if (frames < 1 || step < 1 || rounds < 1) {
    std::cerr << "bench_pipeline: --frames, --step and --rounds must be at least 1\n";
    return 2;
  }
  if (candidate_mission.empty()) candidate_mission = baseline_mission;
  if (threads >= 0) cv::setNumThreads(threads);

  try {
    std::vector<cv::Mat> images;
    if (!input.empty()) {
      images = read_frames(input, frames, step);
    } else {
#ifdef AIE_HAVE_SIM
      images = simulated_frames(frames);
#else
      std::cerr << "bench_pipeline: built without the simulator; give --input\n";
      return 2;
#endif
    }

    const auto registry = aie::host::PluginRegistry::discover();
    Side sides[2];
    const std::string missions[2] = {baseline_mission, candidate_mission};
    const std::string models[2] = {baseline_model, candidate_model};
    for (int s = 0; s < 2; ++s) {
      auto mission = aie::host::load_mission(missions[s]);
      set_model(mission, models[s]);
      aie::host::validate_mission(mission, registry);
      sides[s].name = missions[s] + (models[s].empty() ? "" : " + " + fs::path(models[s]).filename().string());
      sides[s].chain = std::make_unique<aie::host::EnhancementChain>(mission, registry);
    }

    // Warm-up pass (first-call allocations, OpenCV's lazy initialisation), not timed.
    uint64_t index = 0;
    for (const auto& img : images) {
      for (auto& side : sides) side.chain->process(img, index, index / 20.0);
      ++index;
    }
    std::vector<double> ratios;
    for (int r = 0; r < rounds; ++r) {
      double round_sum[2] = {0, 0};
      for (size_t i = 0; i < images.size(); ++i, ++index) {
        // Alternate which side goes first, so neither always finds the caches warm.
        for (int k = 0; k < 2; ++k) {
          const int s = (static_cast<int>(i) + r + k) % 2;
          Side& side = sides[s];
          const auto t0 = std::chrono::steady_clock::now();
          const auto result = side.chain->process(images[i], index, index / 20.0);
          const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
          if (result.failed) throw std::runtime_error(side.name + ": " + result.error);
          side.wall.push_back(ms);
          side.classify.push_back(result.classify_ms);
          side.assess.push_back(result.assess_ms);
          side.plan.push_back(result.plan_ms);
          side.enhance.push_back(result.enhance_ms);
          round_sum[s] += ms;
          if (r == rounds - 1) {
            side.chains[result.chain]++;
            side.labels.push_back(result.label);
          }
        }
      }
      for (int s = 0; s < 2; ++s) sides[s].round_ms.push_back(round_sum[s] / static_cast<double>(images.size()));
      ratios.push_back(round_sum[1] / std::max(1e-9, round_sum[0]));
    }

    std::printf("front end per frame, %zu frames x %d rounds, interleaved in one process (ms, mean)\n",
                images.size(), rounds);
    std::printf("%-10s %14s %14s %8s\n", "stage", "baseline", "candidate", "ratio");
    const std::pair<const char*, std::vector<double> Side::*> rows[] = {{"classify", &Side::classify},
                                                                       {"assess", &Side::assess},
                                                                       {"plan", &Side::plan},
                                                                       {"enhance", &Side::enhance},
                                                                       {"total", &Side::wall}};
    for (const auto& [name, field] : rows) {
      const double b = mean(sides[0].*field), c = mean(sides[1].*field);
      std::printf("%-10s %14.3f %14.3f %8.3f\n", name, b, c, b > 0 ? c / b : 0.0);
    }
    std::printf("median per frame: baseline %.3f ms, candidate %.3f ms\n", median(sides[0].wall),
                median(sides[1].wall));
    const auto [lo, hi] = std::minmax_element(ratios.begin(), ratios.end());
    std::printf("ratio candidate / baseline (median of %d rounds): %.3f (rounds %.3f-%.3f)\n", rounds,
                median(ratios), *lo, *hi);
    int agree = 0;
    for (size_t i = 0; i < sides[0].labels.size(); ++i) agree += sides[0].labels[i] == sides[1].labels[i];
    std::printf("labels the same on %d of %zu frames\n", agree, sides[0].labels.size());
    for (int s = 0; s < 2; ++s) {
      std::printf("%s (%s) plans:", s == 0 ? "baseline" : "candidate", sides[s].name.c_str());
      for (const auto& [chain, n] : sides[s].chains) std::printf(" %s %d", chain.c_str(), n);
      std::printf("\n");
    }
    std::printf("peak_rss_mb %.0f\n", peak_rss_mb());
  } catch (const std::exception& e) {
    std::cerr << "bench_pipeline: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
