// Options and helpers shared by several subcommands.
#pragma once

#include <string>
#include <vector>

#include <boost/program_options.hpp>

#include "aie/dataset/sequence.hpp"
#include "aie/host/mission.hpp"
#include "aie/host/plugin_registry.hpp"

namespace aie::cli {

namespace po = boost::program_options;

// Adds --plugin-path (repeatable).
void add_plugin_options(po::options_description& desc);

// Discovers plugins from --plugin-path, the mission's plugin_dirs (if any),
// AIE_PLUGIN_PATH and the default directories.
aie::host::PluginRegistry make_registry(const po::variables_map& vm, const aie::host::Mission* mission = nullptr);

// Parses argv; prints help and returns false (with *exit_code) on --help or
// a usage error.
bool parse_command_line(int argc, char** argv, const po::options_description& desc,
                        const po::positional_options_description* positional, po::variables_map& vm,
                        const std::string& usage, int* exit_code);

// Takes the global --log-level LEVEL (or --log-level=LEVEL) out of argv,
// wherever it stands, and sets the SLAM core's log level. False, with
// *error, for a missing or unknown level.
bool take_log_level_option(int& argc, char** argv, std::string* error);

// "a,b,,c" -> {"a", "b", "c"}: a comma-separated option's items, empty ones dropped.
std::vector<std::string> split_list(const std::string& s);

// "key=value" -> a typed Param (integer, number, true/false, else text).
aie::v1::Param parse_param_assignment(const std::string& kv);

// The params of a ParamSet as a JSON object.
std::string params_json(const aie::v1::ParamSet& params);

}  // namespace aie::cli

namespace aie::cli {

// Image files of a folder (or a file itself), as the dataset readers see them.
using aie::dataset::list_image_files;

// True when stderr is a terminal (progress lines go there, unless --quiet).
bool stderr_is_terminal();

}  // namespace aie::cli
