// aie experiment: the paper's comparison on simulated sequences — every
// condition x every mission, one row each: initialisation, tracked share,
// keyframes, map points, ATE; a Markdown table (the README's results) and JSON.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <boost/algorithm/string.hpp>
#include <boost/filesystem.hpp>

#include "aie/host/json.hpp"
#include "aie/pipeline/run.hpp"
#include "aie/sim/simulate.hpp"
#include "command.hpp"
#include "common.hpp"

namespace fs = boost::filesystem;

namespace {

int run_experiment(int argc, char** argv) {
  namespace po = aie::cli::po;
  po::options_description desc("aie experiment");
  desc.add_options()("help,h", "show this help")(
      "conditions", po::value<std::string>()->default_value("normal,lowlight_A,lowlight_B,lowlight_C,turbid_A,turbid_B,turbid_C,lowlight_turbid,dynamic"),
      "comma-separated simulator conditions")(
      "missions", po::value<std::string>()->default_value("baseline,default"), "comma-separated missions")(
      "trajectory", po::value<std::string>()->default_value("loop"), "loop | lawnmower | figure8")(
      "frames", po::value<int>()->default_value(400), "frames per sequence")(
      "seed", po::value<uint64_t>()->default_value(1), "simulator seed (the SLAM runs deterministic)")(
      "out", po::value<std::string>()->required(), "working directory: sequences/, runs/, results.md, results.json")(
      "quiet,q", "no progress");
  aie::cli::add_plugin_options(desc);
  po::variables_map vm;
  int rc = 0;
  const std::string usage = "aie experiment --out DIR [--conditions a,b] [--missions baseline,default] [--frames N]";
  if (!aie::cli::parse_command_line(argc, argv, desc, nullptr, vm, usage, &rc)) return rc;
  const auto conditions = aie::cli::split_list(vm["conditions"].as<std::string>());
  const auto missions = aie::cli::split_list(vm["missions"].as<std::string>());
  const fs::path out = vm["out"].as<std::string>();
  const bool quiet = vm.count("quiet") > 0;
  try {
    fs::create_directories(out);
    std::ostringstream md;
    md << "| condition | mission | init (s) | tracked (of them posed after init) | keyframes | map points | ATE RMS (mm) | ATE / distance | scale drift "
          "| fps |\n"
       << "|---|---|---|---|---|---|---|---|---|---|\n";
    std::vector<std::string> records;
    for (const auto& cond : conditions) {
      aie::sim::SimulateOptions so;
      so.out_dir = (out / "sequences" / cond).string();
      so.condition = cond;
      so.trajectory.shape = vm["trajectory"].as<std::string>();
      so.trajectory.frames = vm["frames"].as<int>();
      so.seed = vm["seed"].as<uint64_t>();
      if (!quiet) std::cerr << "simulating " << cond << " (" << so.trajectory.frames << " frames)\n";
      aie::sim::simulate_sequence(so);
      for (const auto& mission : missions) {
        aie::pipeline::RunOptions ro;
        ro.mission = mission;
        ro.dataset = so.out_dir;
        ro.out_dir = (out / "runs" / (cond + "__" + mission)).string();
        ro.deterministic = true;
        ro.quiet = quiet;
        ro.progress = !quiet && aie::cli::stderr_is_terminal();
        if (vm.count("plugin-path")) ro.plugin_paths = vm["plugin-path"].as<std::vector<std::string>>();
        if (!quiet) std::cerr << "running " << mission << " on " << cond << '\n';
        const auto s = aie::pipeline::run(ro);
        md << std::fixed << "| " << cond << " | " << mission << " | ";
        if (s.init_time_s >= 0) md << std::setprecision(2) << s.init_time_s; else md << "never";
        md << " | " << std::setprecision(1) << (s.frames_total ? 100.0 * s.frames_tracked / s.frames_total : 0.0)
           << "% (" << s.frames_posed_after_init << ") | " << s.keyframes << " | " << s.map_points << " | ";
        if (s.has_ate)
          md << std::setprecision(2) << 1000 * s.ate.ate.rms << " | " << std::setprecision(3)
             << 100.0 * s.ate.ate.rms / std::max(s.distance_travelled_m, 1e-9) << "% | ";
        else
          md << "— | — | ";
        if (s.has_ate && std::isfinite(s.ate.scale_drift))
          md << std::setprecision(2) << s.ate.scale_drift << " | ";
        else
          md << "— | ";
        md << std::setprecision(1) << s.fps << " |\n";
        records.push_back("{\"condition\":" + aie::host::json_escape(cond) + ",\"run\":" + s.metrics_json + "}");
      }
    }
    std::ofstream((out / "results.md").string()) << md.str();
    std::ofstream((out / "results.json").string()) << aie::host::JsonObject().add("results", records).str() << '\n';
    std::cout << md.str();
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "aie experiment: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

AIE_COMMAND(experiment, "conditions x missions on simulated sequences: the results table (Markdown, JSON)", run_experiment)
