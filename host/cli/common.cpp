#include "common.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <iostream>

#include <boost/algorithm/string.hpp>
#include <boost/filesystem/operations.hpp>

#include "aie/host/json.hpp"
#include "aie/slam/log.hpp"

namespace aie::cli {

bool take_log_level_option(int& argc, char** argv, std::string* error) {
  const std::string option = "--log-level";
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg != option && arg.rfind(option + "=", 0) != 0) {
      argv[kept++] = argv[i];
      continue;
    }
    std::string value;
    if (arg == option) {
      if (i + 1 >= argc) {
        *error = option + " wants a level: trace, debug, info, warn, error or off";
        return false;
      }
      value = argv[++i];
    } else {
      value = arg.substr(option.size() + 1);
    }
    const auto level = aie::slam::log::parse_level(value);
    if (!level) {
      *error = option + " wants trace, debug, info, warn, error or off, not '" + value + "'";
      return false;
    }
    aie::slam::log::set_level(*level);
    aie::host::set_plugin_log_level(value);  // the plugins' lines follow the same level
  }
  argc = kept;
  argv[argc] = nullptr;
  return true;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  boost::split(out, s, boost::is_any_of(","));
  out.erase(std::remove_if(out.begin(), out.end(), [](const std::string& x) { return x.empty(); }), out.end());
  return out;
}

void add_plugin_options(po::options_description& desc) {
  desc.add_options()("plugin-path", po::value<std::vector<std::string>>()->composing(),
                     "extra plugin file or directory (repeatable, must exist; searched before AIE_PLUGIN_PATH and "
                     "the built-in directories: a plugin found here wins over one of the same name there)");
}

aie::host::PluginRegistry make_registry(const po::variables_map& vm, const aie::host::Mission* mission) {
  aie::host::PluginRegistry::Options o;
  if (vm.count("plugin-path")) o.extra_dirs = vm["plugin-path"].as<std::vector<std::string>>();
  // A mistyped folder would otherwise leave the built-in copy of a plugin to run unnoticed.
  for (const auto& p : o.extra_dirs) {
    boost::system::error_code ec;
    if (!boost::filesystem::exists(p, ec)) throw std::runtime_error("--plugin-path " + p + ": no such file or directory");
  }
  if (mission)
    for (const auto& d : mission->plugin_dirs()) o.extra_dirs.push_back(d);
  return aie::host::PluginRegistry::discover(o);
}

bool parse_command_line(int argc, char** argv, const po::options_description& desc,
                        const po::positional_options_description* positional, po::variables_map& vm,
                        const std::string& usage, int* exit_code) {
  try {
    auto parser = po::command_line_parser(argc, argv).options(desc);
    if (positional) parser.positional(*positional);
    po::store(parser.run(), vm);
    if (vm.count("help")) {
      std::cout << "usage: " << usage << "\n\n" << desc << '\n';
      *exit_code = 0;
      return false;
    }
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "aie " << argv[0] << ": " << e.what() << "\nusage: " << usage << "\n(aie " << argv[0]
              << " --help for the options)\n";
    *exit_code = 2;
    return false;
  }
  return true;
}

aie::v1::Param parse_param_assignment(const std::string& kv) {
  const size_t eq = kv.find('=');
  if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--param wants name=value, got '" + kv + "'");
  aie::v1::Param p;
  p.set_name(kv.substr(0, eq));
  const std::string v = kv.substr(eq + 1);
  char* end = nullptr;
  if (v == "true" || v == "false") {
    p.set_flag(v == "true");
    return p;
  }
  const long long i = std::strtoll(v.c_str(), &end, 10);
  if (!v.empty() && end && *end == '\0') {
    p.set_integer(i);
    return p;
  }
  const double d = std::strtod(v.c_str(), &end);
  if (!v.empty() && end && *end == '\0') {
    p.set_number(d);
    return p;
  }
  p.set_text(v);
  return p;
}

std::string params_json(const aie::v1::ParamSet& params) {
  aie::host::JsonObject o;
  for (const auto& p : params.params()) {
    switch (p.value_case()) {
      case aie::v1::Param::kNumber: o.add(p.name(), p.number()); break;
      case aie::v1::Param::kInteger: o.add(p.name(), static_cast<long long>(p.integer())); break;
      case aie::v1::Param::kFlag: o.add(p.name(), p.flag()); break;
      case aie::v1::Param::kText: o.add(p.name(), p.text()); break;
      default: o.raw(p.name(), "null"); break;
    }
  }
  return o.str();
}

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

}  // namespace aie::cli
