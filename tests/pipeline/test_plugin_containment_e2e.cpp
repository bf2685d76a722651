// Plugins are contained, through real `aie` processes: a plugin whose
// initialiser throws, sitting on the search path, is listed as refused by
// `aie plugins` and does not stop `aie run --mission baseline`; with
// --isolate-plugins (or the mission's isolation { }) a plugin that crashes or
// overruns the per-frame limit costs its frame, is named, and is counted in
// metrics.json, and under --strict the run ends with the plugin-failure code.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "run_support.hpp"

namespace fs = boost::filesystem;
using aie::test::slurp;
using Json = nlohmann::json;

namespace {

const std::string kBad = AIE_BAD_PLUGIN_DIR;

const fs::path& work() {
  static const aie::test::WorkDir dir("aie-containment");
  return dir.path;
}

const fs::path& sequence() {
  static const fs::path seq = aie::test::simulated(work() / "seq", "normal", 30, 3);
  return seq;
}

// `aie ARGS...` with AIE_PLUGIN_PATH as given and its own scan cache.
aie::test::ProcessResult run_aie(std::vector<std::string> args, const std::string& plugin_path = "") {
  static int n = 0;
  const std::string base = (work() / ("call" + std::to_string(++n))).string();
  args.insert(args.begin(), AIE_EXE);
  return aie::test::run_process(
      args, base, {{"AIE_PLUGIN_PATH", plugin_path}, {"AIE_PLUGIN_CACHE", (work() / "plugins.cache").string()}});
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
  // The initialiser's exception leaves through glibc's dlopen, declared not
  // to throw, so what happens depends on the code the compiler made around
  // that call: the plain build terminates the scanner (SIGABRT), the
  // AddressSanitizer build lets it reach the scanner's handler, which reports
  // it. The file is refused with a reason either way.
#if defined(__SANITIZE_ADDRESS__)
  EXPECT_NE(r.out.find("loading it threw: bad_init_throws: deliberate failure in a static initialiser"),
            std::string::npos)
      << r.out;
#else
  EXPECT_NE(r.out.find("killed the scanning process with SIGABRT"), std::string::npos) << r.out;
#endif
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
