// The commands this build left out (host/cli/CMakeLists.txt): `aie --help`
// lists each as not built and why, and running one fails saying the same.
#include <iostream>
#include <string>

#include "command.hpp"

namespace {

struct NotBuilt {
  const char* command;
  const char* reason;
};

// The last entry only ends the list: an array may not be empty.
const NotBuilt kNotBuilt[] = {
#include "not_built_commands.inc"
    {nullptr, nullptr}};

const bool registered = [] {
  for (const auto& c : kNotBuilt) {
    if (c.command == nullptr) break;
    const std::string name = c.command, reason = c.reason;
    aie::cli::commands()[name] = aie::cli::Command{"not built: " + reason, [name, reason](int, char**) {
                                                     std::cerr << "aie " << name << ": not built: " << reason << '\n';
                                                     return 1;
                                                   }};
  }
  return true;
}();

}  // namespace
