// aie-plugin-host: the subprocess that runs plugin code away from the host.
//   aie-plugin-host scan FD PATH       reads one plugin's descriptor (PluginRegistry)
//   aie-plugin-host chain CTRL_FD ...  serves an enhancement chain (isolated_chain.hpp)
#include <cstdlib>
#include <iostream>
#include <string>

#include "aie/host/plugin_registry.hpp"
#include "aie/isolation/isolated_chain.hpp"

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "scan" && argc == 4) {
    const int code = aie::host::scan_plugin_to_fd(std::atoi(argv[2]), argv[3]);
    // _exit: a plugin's static destructors must not get to change the outcome.
    std::cout.flush();
    std::_Exit(code);
  }
  if (mode == "chain") return aie::isolation::serve_chain(argc - 2, argv + 2);
  std::cerr << "aie-plugin-host: a helper of aie, started by it: scan FD PATH | chain ...\n";
  return 2;
}
