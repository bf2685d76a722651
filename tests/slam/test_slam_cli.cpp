// The SLAM log through the `aie` binary: the global --log-level reaches the
// core on a short run, and a bad level is a usage error that names the option.
#include <gtest/gtest.h>

#include <boost/filesystem.hpp>

#include <cstdio>
#include <string>

namespace fs = boost::filesystem;

namespace {

std::string run(const std::string& cmd, int* rc) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return out;
  char buf[512];
  while (fgets(buf, sizeof(buf), p)) out += buf;
  const int status = pclose(p);
  *rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

const std::string kAie = std::string(AIE_BINARY_DIR) + "/bin/aie";

TEST(SlamLogCli, DebugLinesOnlyWithLogLevelDebug) {
  if (!fs::exists(kAie)) GTEST_SKIP() << "build the aie target first (" << kAie << ")";
  const fs::path dir = fs::path(AIE_BINARY_DIR) / "test_tmp" / "slam_log_cli";
  fs::remove_all(dir);
  int rc = 0;
  std::string out = run(kAie + " simulate --out " + (dir / "sequence").string() + " --frames 12 --scale 0.5 --quiet", &rc);
  ASSERT_EQ(rc, 0) << out;
  // Deterministic: local mapping runs in step with tracking, so its debug lines
  // are there however loaded the machine is (threaded, a 12-frame run can end
  // before the mapping thread gets to its local BA).
  const std::string run_cmd = kAie + " run --deterministic --mission baseline --dataset " + (dir / "sequence").string() + " --out " +
                              (dir / "run").string() + " --quiet";
  out = run(run_cmd + " --log-level debug", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("[slam debug] init frame 1: "), std::string::npos) << out;
  EXPECT_NE(out.find("[slam debug] local BA kf "), std::string::npos) << out;
  EXPECT_EQ(out.find("[slam trace]"), std::string::npos) << out;
  // Before the command name too, and at the default level (warn) nothing of it.
  out = run(kAie + " --log-level=trace" + run_cmd.substr(kAie.size()), &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("[slam trace] kfdec frame "), std::string::npos) << out;
  out = run("env -u AIE_SLAM_DEBUG " + run_cmd, &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(out.find("[slam debug]"), std::string::npos) << out;
}

TEST(SlamLogCli, AnUnknownLevelIsAUsageErrorNamingTheOption) {
  if (!fs::exists(kAie)) GTEST_SKIP() << "build the aie target first (" << kAie << ")";
  int rc = 0;
  std::string out = run(kAie + " run --log-level bogus --dataset unused --out unused", &rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("--log-level"), std::string::npos) << out;
  EXPECT_NE(out.find("'bogus'"), std::string::npos) << out;
  out = run(kAie + " metrics --log-level", &rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("--log-level wants a level"), std::string::npos) << out;
}

}  // namespace
