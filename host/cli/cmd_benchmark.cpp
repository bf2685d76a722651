// aie benchmark: the missions over a folder of independent sequences, N runs
// each, beside the reference system's stored figures (host/benchmark).
#include <algorithm>
#include <iostream>


#include "aie/benchmark/benchmark.hpp"
#include "command.hpp"
#include "common.hpp"

namespace {

int run_benchmark(int argc, char** argv) {
  namespace po = aie::cli::po;
  po::options_description desc("aie benchmark");
  desc.add_options()("help,h", "show this help")(
      "sequences", po::value<std::string>()->required(),
      "folder of sequences (each: rgb.txt or video.mp4, groundtruth.txt, camera.yaml, optional labels.txt)")(
      "only", po::value<std::string>()->default_value(""), "comma-separated sequence names (default: all)")(
      "missions", po::value<std::string>()->default_value("baseline,default"), "comma-separated missions")(
      "runs", po::value<int>()->default_value(5), "runs per sequence and mission (median and spread)")(
      "frames", po::value<int64_t>()->default_value(-1), "stop each run after this many frames")(
      "deterministic", "seeded, synchronous local mapping (default: threaded, as a user runs)")(
      "reference", po::value<std::string>()->default_value(""),
      "results table of another system (Markdown; default: the sequences folder's README.md, if it has one)")(
      "out", po::value<std::string>()->required(), "working directory: runs/, results.md, results.json")(
      "quiet,q", "no progress");
  aie::cli::add_plugin_options(desc);
  po::variables_map vm;
  int rc = 0;
  const std::string usage =
      "aie benchmark --sequences DIR --out DIR [--missions baseline,default] [--runs 5] [--only a,b] [--frames N]";
  if (!aie::cli::parse_command_line(argc, argv, desc, nullptr, vm, usage, &rc)) return rc;
  aie::benchmark::Options o;
  o.sequences_dir = vm["sequences"].as<std::string>();
  o.only = aie::cli::split_list(vm["only"].as<std::string>());
  o.missions = aie::cli::split_list(vm["missions"].as<std::string>());
  o.runs = vm["runs"].as<int>();
  o.max_frames = vm["frames"].as<int64_t>();
  o.deterministic = vm.count("deterministic") > 0;
  o.reference = vm["reference"].as<std::string>();
  o.out_dir = vm["out"].as<std::string>();
  if (vm.count("plugin-path")) o.plugin_paths = vm["plugin-path"].as<std::vector<std::string>>();
  o.quiet = vm.count("quiet") > 0;
  o.progress = !o.quiet && aie::cli::stderr_is_terminal();
  try {
    const auto result = aie::benchmark::run_benchmark(o);
    std::cout << aie::benchmark::markdown_table(result);
    if (!o.quiet) std::cerr << "results in " << o.out_dir << "/results.md and results.json\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "aie benchmark: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

AIE_COMMAND(benchmark, "missions over independent sequences, N runs each, beside ORB-SLAM3's stored results",
            run_benchmark)
