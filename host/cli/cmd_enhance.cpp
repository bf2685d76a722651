// aie enhance: run one enhancer, or a mission's whole chain, over images;
// write the enhanced images and one JSON line per image.
#include <chrono>
#include <fstream>
#include <iostream>

#include <boost/filesystem.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aie/host/enhancement_chain.hpp"
#include "aie/host/json.hpp"
#include "aie/metrics/metrics.hpp"
#include "aie/sdk/params.hpp"
#include "command.hpp"
#include "common.hpp"

namespace fs = boost::filesystem;
using aie::host::JsonObject;

namespace {

std::string quality_json(const aie::metrics::ImageQuality& q) {
  return JsonObject()
      .add("uciqe", q.uciqe)
      .add("uiqm", q.uiqm)
      .add("uicm", q.uicm)
      .add("uism", q.uism)
      .add("uiconm", q.uiconm)
      .add("brightness", q.brightness)
      .str();
}

std::string metrics_json(const aie::v1::EnhancerMetrics& m) {
  JsonObject o;
  for (const auto& v : m.values()) o.add(v.name(), v.value());
  return o.str();
}

// A one-plugin mission, as if written in a file.
aie::host::Mission single_plugin_mission(const std::string& plugin, const std::vector<std::string>& assignments) {
  std::string text = "name: \"enhance " + plugin + "\"\n";
  aie::host::Mission m = aie::host::parse_mission(text, "<command line>");
  auto* e = m.config.add_enhancers();
  e->set_plugin(plugin);
  for (const auto& a : assignments) *e->add_params() = aie::cli::parse_param_assignment(a);
  m.config.mutable_fixed_plan()->add_stages()->mutable_step()->set_plugin(plugin);
  return m;
}

int run_enhance(int argc, char** argv) {
  namespace po = aie::cli::po;
  po::options_description desc("aie enhance");
  desc.add_options()("help,h", "show this help")("plugin", po::value<std::string>(), "one enhancer plugin to run")(
      "param", po::value<std::vector<std::string>>()->composing(), "name=value for --plugin (repeatable)")(
      "mission", po::value<std::string>(), "a mission file or name: its whole chain runs (classifier, fusion, enhancers)")(
      "input", po::value<std::string>()->required(), "an image file or a directory of images")(
      "out", po::value<std::string>()->required(), "output directory (created)")(
      "recursive", "descend into subdirectories of --input")(
      "strict", "stop at the first image a plugin fails on")("no-metrics", "skip the before/after quality metrics")(
      "quiet,q", "no progress line");
  aie::cli::add_plugin_options(desc);
  po::variables_map vm;
  int rc = 0;
  const std::string usage =
      "aie enhance (--plugin NAME [--param k=v]... | --mission M) --input FILE|DIR --out DIR";
  if (!aie::cli::parse_command_line(argc, argv, desc, nullptr, vm, usage, &rc)) return rc;
  if (vm.count("plugin") == vm.count("mission")) {
    std::cerr << "aie enhance: give exactly one of --plugin and --mission\nusage: " << usage << '\n';
    return 2;
  }
  if (vm.count("param") && !vm.count("plugin")) {
    std::cerr << "aie enhance: --param goes with --plugin (a mission carries its own parameters)\n";
    return 2;
  }

  try {
    const aie::host::Mission mission =
        vm.count("mission") ? aie::host::load_mission(vm["mission"].as<std::string>())
                            : single_plugin_mission(vm["plugin"].as<std::string>(),
                                                    vm.count("param") ? vm["param"].as<std::vector<std::string>>()
                                                                      : std::vector<std::string>{});
    const auto registry = aie::cli::make_registry(vm, &mission);
    aie::host::validate_mission(mission, registry);
    aie::host::EnhancementChain chain(mission, registry, aie::host::EnhancementChain::Options{vm.count("strict") > 0});

    const std::string input = vm["input"].as<std::string>();
    const auto files = aie::cli::list_image_files(input, vm.count("recursive") > 0);
    if (files.empty()) throw std::runtime_error(input + ": no images found");
    const fs::path out_dir = vm["out"].as<std::string>();
    fs::create_directories(out_dir);
    std::ofstream jsonl((out_dir / "enhance.jsonl").string());
    if (!jsonl) throw std::runtime_error((out_dir / "enhance.jsonl").string() + ": cannot write");

    const bool progress = !vm.count("quiet") && aie::cli::stderr_is_terminal();
    const bool with_metrics = !vm.count("no-metrics");
    const fs::path in_root = fs::is_directory(input) ? fs::path(input) : fs::path(input).parent_path();
    int failures = 0;
    const auto t_start = std::chrono::steady_clock::now();
    for (size_t i = 0; i < files.size(); ++i) {
      const std::string& path = files[i];
      JsonObject rec;
      rec.add("input", path);
      const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
      if (img.empty()) {
        ++failures;
        rec.add("error", "cannot read image (missing or corrupt)");
        std::cerr << "aie enhance: " << path << ": cannot read image (missing or corrupt); skipped\n";
        std::cout << rec.str() << '\n';
        jsonl << rec.str() << '\n';
        continue;
      }
      auto r = chain.process(img, i, static_cast<double>(i));
      fs::path rel = fs::path(path).lexically_relative(in_root);
      if (rel.empty() || rel.string().rfind("..", 0) == 0) rel = fs::path(path).filename();
      fs::path out_path = out_dir / rel;
      out_path.replace_extension(".png");
      fs::create_directories(out_path.parent_path());
      if (!cv::imwrite(out_path.string(), r.image)) throw std::runtime_error(out_path.string() + ": cannot write image");
      rec.add("output", out_path.string()).add("chain", r.chain);
      if (!r.label.empty()) rec.add("label", r.label);
      std::vector<std::string> steps;
      for (const auto& s : r.steps)
        steps.push_back(JsonObject()
                            .add("plugin", s.plugin)
                            .raw("params", aie::cli::params_json(s.overrides))
                            .add("time_ms", s.ms)
                            .raw("metrics", metrics_json(s.metrics))
                            .str());
      rec.add("steps", steps);
      // Mission-wide parameters of each enhancer (a step's params override them).
      JsonObject mission_params;
      for (const auto& e : mission.config.enhancers())
        mission_params.raw(e.plugin(), aie::cli::params_json(aie::sdk::to_param_set(e.params())));
      rec.add("parameters", mission_params);
      rec.add("time_ms", r.enhance_ms).add("total_ms", r.total_ms);
      if (!r.plan.reason().empty()) rec.add("reason", r.plan.reason());
      if (r.failed) {
        ++failures;
        rec.add("error", r.error);
        std::cerr << "aie enhance: " << path << ": " << r.error << "; written unenhanced\n";
      }
      if (with_metrics) {
        rec.raw("before", quality_json(aie::metrics::measure(img)));
        rec.raw("after", quality_json(aie::metrics::measure(r.image)));
      }
      std::cout << rec.str() << '\n';
      jsonl << rec.str() << '\n';
      if (progress) {
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
        const double fps = (i + 1) / std::max(s, 1e-9);
        std::cerr << "\r" << (i + 1) << "/" << files.size() << " images, " << static_cast<int>(fps * 10) / 10.0
                  << " img/s, ETA " << static_cast<int>((files.size() - i - 1) / std::max(fps, 1e-9)) << " s   "
                  << std::flush;
      }
    }
    if (progress) std::cerr << '\n';
    if (failures) {
      std::cerr << "aie enhance: " << failures << " of " << files.size() << " images failed (see above)\n";
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "aie enhance: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

AIE_COMMAND(enhance, "run an enhancer or a mission's chain over images, with before/after metrics", run_enhance)
