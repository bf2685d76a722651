// Plugins are contained, through real `aie` processes: a plugin whose
// initialiser throws, sitting on the search path, is listed as refused by
// `aie plugins` and does not stop `aie run --mission baseline`; with
// --isolate-plugins (or the mission's isolation { }) a plugin that crashes or
// overruns the per-frame limit costs its frame, is named, and is counted in
// metrics.json, and under --strict the run ends with the plugin-failure code.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "aie/sim/simulate.hpp"

namespace fs = boost::filesystem;
using Json = nlohmann::json;

namespace {

const std::string kBad = AIE_BAD_PLUGIN_DIR;

struct WorkDir {
  fs::path path = fs::temp_directory_path() / fs::unique_path("aie-containment-%%%%-%%%%");
  WorkDir() { fs::create_directories(path); }
  ~WorkDir() {
    boost::system::error_code ec;
    fs::remove_all(path, ec);
  }
};

const fs::path& work() {
  static const WorkDir dir;
  return dir.path;
}

const fs::path& sequence() {
  static const fs::path seq = [] {
    aie::sim::SimulateOptions o;
    o.out_dir = (work() / "seq").string();
    o.trajectory.frames = 30;
    o.seed = 3;
    aie::sim::simulate_sequence(o);
    return fs::path(o.out_dir);
  }();
  return seq;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p.string());
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Result {
  int code = -1;  // exit status; -1 when killed
  std::string out, err;
};

// `aie ARGS...` with AIE_PLUGIN_PATH as given and its own scan cache.
Result run_aie(std::vector<std::string> args, const std::string& plugin_path = "") {
  static int n = 0;
  const std::string base = (work() / ("call" + std::to_string(++n))).string();
  args.insert(args.begin(), AIE_EXE);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int o = ::open((base + ".out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open((base + ".err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    ::setenv("AIE_PLUGIN_PATH", plugin_path.c_str(), 1);
    ::setenv("AIE_PLUGIN_CACHE", (work() / "plugins.cache").c_str(), 1);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(base + ".out"), slurp(base + ".err")};
}

std::string mission(const std::string& name, const std::string& plugin, const std::string& params,
                    const std::string& more = "") {
  const fs::path path = work() / (name + ".pbtxt");
  std::ofstream(path.string()) << "name: \"" << name << "\"\nplugin_dirs: \"" << kBad << "\"\nenhancers { plugin: \""
                               << plugin << "\" " << params << " }\nfixed_plan { stages { step { plugin: \""
                               << plugin << "\" } } }\n"
                               << more;
  return path.string();
}

std::vector<std::string> run_args(const std::string& mission_file, const std::string& out) {
  return {"run", "--mission", mission_file, "--dataset", sequence().string(), "--out", (work() / out).string(),
          "--deterministic", "--quiet"};
}

}  // namespace

TEST(PluginContainment, PluginsListsTheBadFileWithItsReasonAndTheOthers) {
  const auto r = run_aie({"plugins", "--plugin-path", kBad});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("refused: " + fs::canonical(kBad + "/bad_init_throws.so").string() + ": "), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("killed the scanning process with SIGABRT"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bad_segfault  (enhancer"), std::string::npos) << r.out;
  const auto j = run_aie({"plugins", "--json", "--plugin-path", kBad});
  ASSERT_EQ(j.code, 0) << j.err;
  EXPECT_NO_THROW(Json::parse(j.out)) << j.out;  // a plugin's output cannot garble it
}

TEST(PluginContainment, ABaselineRunIgnoresABadPluginOnTheSearchPath) {
  const auto r = run_aie({"run", "--mission", "baseline", "--dataset", sequence().string(), "--out",
                      (work() / "baseline").string(), "--quiet"},
                     kBad);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(work() / "baseline" / "trajectory.txt"));
}

TEST(PluginContainment, AnIsolatedRunContainsACrashAndCountsIt) {
  const auto args = run_args(mission("segv", "bad_segfault", "params { name: \"fail_on\" integer: 5 }"), "segv");
  auto isolated = args;
  isolated.push_back("--isolate-plugins");
  const auto r = run_aie(isolated);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("plugin 'bad_segfault' crashed the plugin host (SIGSEGV) on frame 5"), std::string::npos)
      << r.err;
  const Json m = Json::parse(slurp(work() / "segv" / "metrics.json"));
  EXPECT_EQ(m["frames_total"], 30);
  EXPECT_EQ(m["enhancement_failures"], 1);
  EXPECT_EQ(m["plugins_isolated"], true);
  EXPECT_EQ(m["plugin_failures"], Json::parse(R"({"bad_segfault": 1})"));

  isolated.push_back("--strict");
  isolated[6] = (work() / "segv_strict").string();
  const auto s = run_aie(isolated);
  EXPECT_EQ(s.code, 5) << s.err;
  EXPECT_NE(s.err.find("plugin 'bad_segfault'"), std::string::npos) << s.err;
}

TEST(PluginContainment, TheMissionsIsolationSettingHasAPerFrameLimit) {
  const auto file = mission("slow", "bad_sleep", "params { name: \"fail_on\" integer: 3 } params { name: \"sleep_s\" number: 20 }",
                            "isolation { isolate_plugins: true frame_timeout_s: 0.3 }\n");
  const auto r = run_aie(run_args(file, "slow"));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("plugin 'bad_sleep' took longer than the 0.3 s per-frame limit on frame 3"), std::string::npos)
      << r.err;
  const Json m = Json::parse(slurp(work() / "slow" / "metrics.json"));
  EXPECT_EQ(m["plugin_failures"], Json::parse(R"({"bad_sleep": 1})"));
}
