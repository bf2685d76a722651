// `aie`: the command-line front of the system. Subcommands register
// themselves (command.hpp); this file only dispatches.
#include <cstring>
#include <iostream>

#include "command.hpp"
#include "common.hpp"

namespace aie::cli {
std::map<std::string, Command>& commands() {
  static std::map<std::string, Command> table;
  return table;
}
}  // namespace aie::cli

static void usage(std::ostream& os) {
  os << "usage: aie <command> [options]   (aie <command> --help for its options)\n\ncommands:\n";
  for (const auto& [name, cmd] : aie::cli::commands()) {
    os << "  " << name;
    for (size_t i = name.size(); i < 18; ++i) os << ' ';
    os << cmd.summary << '\n';
  }
  os << "\nevery command also takes:\n"
        "  --log-level L     trace|debug|info|warn|error|off: what the SLAM core and the plugins log (default warn)\n"
        "\naie --version prints the version.\n";
}

int main(int argc, char** argv) {
  std::string log_level_error;
  if (!aie::cli::take_log_level_option(argc, argv, &log_level_error)) {
    std::cerr << "aie: " << log_level_error << '\n';
    return 2;
  }
  if (argc < 2) {
    usage(std::cerr);
    return 2;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    usage(std::cout);
    return 0;
  }
  if (name == "--version") {
    std::cout << "aie " << AIE_VERSION << '\n';
    return 0;
  }
  auto it = aie::cli::commands().find(name);
  if (it == aie::cli::commands().end()) {
    std::cerr << "aie: unknown command '" << name << "'\n\n";
    usage(std::cerr);
    return 2;
  }
  try {
    return it->second.run(argc - 1, argv + 1);
  } catch (const std::exception& e) {
    std::cerr << "aie " << name << ": " << e.what() << '\n';
    return 1;
  }
}
