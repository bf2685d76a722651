// aie experiment: conditions x missions on simulated sequences, the results
// table (host/experiment).
#include <fstream>
#include <iostream>

#include <boost/algorithm/string/join.hpp>
#include <boost/filesystem.hpp>

#include "aie/experiment/experiment.hpp"
#include "command.hpp"
#include "common.hpp"

namespace {

int run_experiment(int argc, char** argv) {
  namespace po = aie::cli::po;
  const aie::experiment::Options defaults;
  po::options_description desc("aie experiment");
  desc.add_options()("help,h", "show this help")(
      "conditions", po::value<std::string>()->default_value(boost::algorithm::join(defaults.conditions, ",")),
      "comma-separated simulator conditions")(
      "missions", po::value<std::string>()->default_value(boost::algorithm::join(defaults.missions, ",")),
      "comma-separated missions")(
      "trajectory", po::value<std::string>()->default_value(defaults.trajectory), "loop | lawnmower | figure8")(
      "frames", po::value<int>()->default_value(defaults.frames), "frames per sequence")(
      "seed", po::value<uint64_t>()->default_value(defaults.seed), "simulator seed (the SLAM runs deterministic)")(
      "out", po::value<std::string>()->required(), "working directory: sequences/, runs/, results.md, results.json")(
      "judge",
      "judge the loops and merges of the experiment already in --out again (its results.json and sequences' truth), "
      "write places.md and places.json there, run nothing")(
      "quiet,q", "no progress");
  aie::cli::add_plugin_options(desc);
  po::variables_map vm;
  int rc = 0;
  const std::string usage = "aie experiment --out DIR [--conditions a,b] [--missions baseline,default] [--frames N] [--judge]";
  if (!aie::cli::parse_command_line(argc, argv, desc, nullptr, vm, usage, &rc)) return rc;
  aie::experiment::Options o;
  o.conditions = aie::cli::split_list(vm["conditions"].as<std::string>());
  o.missions = aie::cli::split_list(vm["missions"].as<std::string>());
  o.trajectory = vm["trajectory"].as<std::string>();
  o.frames = vm["frames"].as<int>();
  o.seed = vm["seed"].as<uint64_t>();
  o.out_dir = vm["out"].as<std::string>();
  if (vm.count("plugin-path")) o.plugin_paths = vm["plugin-path"].as<std::vector<std::string>>();
  o.quiet = vm.count("quiet") > 0;
  o.progress = !o.quiet && aie::cli::stderr_is_terminal();
  try {
    if (vm.count("judge")) {
      const auto rows = aie::experiment::judge_experiment(o.out_dir);
      const std::string md = aie::experiment::markdown_places(rows);
      std::ofstream((boost::filesystem::path(o.out_dir) / "places.md").string()) << md;
      std::ofstream((boost::filesystem::path(o.out_dir) / "places.json").string())
          << aie::experiment::places_json(rows) << '\n';
      std::cout << md;
      return 0;
    }
    const auto rows = aie::experiment::run_experiment(o);
    std::cout << aie::experiment::markdown_table(rows) << '\n' << aie::experiment::markdown_places(rows);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "aie experiment: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

AIE_COMMAND(experiment, "conditions x missions on simulated sequences: the results table (Markdown, JSON)", run_experiment)
