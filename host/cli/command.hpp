// The `aie` subcommand registry. Each subcommand lives in its own
// cmd_<name>.cpp and registers itself:
//
//   static int run_metrics(int argc, char** argv);   // argv[0] = "metrics"
//   AIE_COMMAND(metrics, "image quality metrics of images or folders", run_metrics)
//
// A command returns the process exit code: 0 success, 1 failure of the work,
// 2 bad usage (unknown flag, missing argument).
#pragma once

#include <functional>
#include <map>
#include <string>

namespace aie::cli {

using CommandFn = std::function<int(int argc, char** argv)>;

struct Command {
  std::string summary;
  CommandFn run;
};

std::map<std::string, Command>& commands();

struct Registrar {
  Registrar(const std::string& name, const std::string& summary, CommandFn fn) {
    commands()[name] = Command{summary, std::move(fn)};
  }
};

}  // namespace aie::cli

#define AIE_COMMAND(NAME, SUMMARY, FN) \
  static const ::aie::cli::Registrar aie_command_registrar_##NAME(#NAME, SUMMARY, FN);
