// aie config check MISSION: parse, then validate against the plugins found.
#include <iostream>

#include "aie/host/enhancement_chain.hpp"
#include "command.hpp"
#include "common.hpp"

namespace {

int run_config(int argc, char** argv) {
  namespace po = aie::cli::po;
  po::options_description desc("aie config check");
  desc.add_options()("help,h", "show this help")("action", po::value<std::string>(), "check")(
      "mission", po::value<std::string>(), "mission file, or a name in config/missions");
  aie::cli::add_plugin_options(desc);
  po::positional_options_description pos;
  pos.add("action", 1).add("mission", 1);
  po::variables_map vm;
  int rc = 0;
  const std::string usage = "aie config check MISSION [--plugin-path DIR]...";
  if (!aie::cli::parse_command_line(argc, argv, desc, &pos, vm, usage, &rc)) return rc;
  if (!vm.count("action") || vm["action"].as<std::string>() != "check" || !vm.count("mission")) {
    std::cerr << "usage: " << usage << '\n';
    return 2;
  }
  try {
    const auto mission = aie::host::load_mission(vm["mission"].as<std::string>());
    const auto reg = aie::cli::make_registry(vm, &mission);
    aie::host::validate_mission(mission, reg);
    // Creating the instances runs each plugin's own checks (model files...).
    aie::host::EnhancementChain chain(mission, reg);
    std::cout << mission.path << ": ok (" << (mission.adaptive() ? "adaptive: " + mission.config.classifier().plugin() + " + " + mission.config.fusion().plugin() : "fixed plan: " + aie::host::describe_plan(mission.config.fixed_plan()))
              << "; enhancers:";
    for (const auto& e : mission.config.enhancers()) std::cout << ' ' << e.plugin();
    if (mission.config.enhancers_size() == 0) std::cout << " none";
    std::cout << ")\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return 1;
  }
}

}  // namespace

AIE_COMMAND(config, "check a mission file: aie config check MISSION", run_config)
