// What the pipeline's tests need around a run: a work folder removed at the
// end, a file's text, a real `aie` (or any) process with its output captured,
// a simulated sequence and the options of a deterministic run, so that each test says what it checks rather than
// how it forks.
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <boost/filesystem.hpp>

// Only tests that link aie_sim see its header; the others get the rest.
#if __has_include("aie/sim/simulate.hpp")
#include "aie/sim/simulate.hpp"
#define AIE_RUN_SUPPORT_SIMULATE 1
#endif
#if __has_include("aie/pipeline/run.hpp")
#include "aie/pipeline/run.hpp"
#define AIE_RUN_SUPPORT_PIPELINE 1
#endif

namespace aie::test {

// A fresh folder under the system's temporary one, removed when it goes
// (CTest runs each test in its own process, so a static one lasts the test).
struct WorkDir {
  boost::filesystem::path path;
  explicit WorkDir(const std::string& prefix)
      : path(boost::filesystem::temp_directory_path() / boost::filesystem::unique_path(prefix + "-%%%%-%%%%")) {
    boost::filesystem::create_directories(path);
  }
  ~WorkDir() {
    boost::system::error_code ec;
    boost::filesystem::remove_all(path, ec);
  }
  WorkDir(const WorkDir&) = delete;
  WorkDir& operator=(const WorkDir&) = delete;
  std::string file(const std::string& name) const { return (path / name).string(); }
};

// The whole text of a file; empty when it cannot be read.
inline std::string slurp(const boost::filesystem::path& p) {
  std::ifstream f(p.string());
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

using Environment = std::vector<std::pair<std::string, std::string>>;

// Starts args[0] with args, its stdout and stderr into the two files and
// `env` set in it; returns its pid, for the caller to signal or wait on.
inline pid_t spawn(std::vector<std::string> args, const std::string& out_file, const std::string& err_file,
                   const Environment& env = {}) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int o = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    for (const auto& [name, value] : env) ::setenv(name.c_str(), value.c_str(), 1);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  return pid;
}

struct ProcessResult {
  int code = -1;  // exit status; -1 when killed
  std::string out, err;
};

// Runs args to its end, its output in `base`.out and `base`.err.
inline ProcessResult run_process(const std::vector<std::string>& args, const std::string& base,
                                 const Environment& env = {}) {
  const pid_t pid = spawn(args, base + ".out", base + ".err", env);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(base + ".out"), slurp(base + ".err")};
}

#ifdef AIE_RUN_SUPPORT_SIMULATE
// A loop in the given water, rendered into `out_dir`.
inline boost::filesystem::path simulated(const boost::filesystem::path& out_dir, const std::string& condition,
                                         int frames, std::uint64_t seed) {
  aie::sim::SimulateOptions o;
  o.out_dir = out_dir.string();
  o.condition = condition;
  o.trajectory.frames = frames;
  o.seed = seed;
  aie::sim::simulate_sequence(o);
  return out_dir;
}
#endif

#ifdef AIE_RUN_SUPPORT_PIPELINE
// A quiet, deterministic run of `mission` over `dataset` into `out_dir`, with
// plugins from `plugin_paths` only: what the pipeline's tests start from.
inline aie::pipeline::RunOptions deterministic_run(const boost::filesystem::path& dataset,
                                                   const boost::filesystem::path& out_dir, const std::string& mission,
                                                   std::vector<std::string> plugin_paths) {
  aie::pipeline::RunOptions o;
  o.mission = mission;
  o.dataset = dataset.string();
  o.out_dir = out_dir.string();
  o.deterministic = true;
  o.quiet = true;
  o.plugin_paths = std::move(plugin_paths);
  return o;
}
#endif

}  // namespace aie::test
