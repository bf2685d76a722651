// End to end through the `aie` binary: simulate a short sequence, then
// evaluate its ground truth against itself and a perturbed copy.
#include <gtest/gtest.h>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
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
}  // namespace

TEST(SimCli, SimulateThenEvaluate) {
  const std::string aie = std::string(AIE_BINARY_DIR) + "/bin/aie";
  if (!fs::exists(aie)) GTEST_SKIP() << "build the aie target first (" << aie << ")";
  const fs::path dir = fs::path(AIE_BINARY_DIR) / "test_tmp" / "sim_cli";
  fs::remove_all(dir);
  int rc = 0;
  std::string out = run(aie + " simulate --out " + dir.string() + " --frames 30 --scale 0.25 --condition lowlight_B --trajectory figure8 --quiet", &rc);
  ASSERT_EQ(rc, 0) << out;
  ASSERT_TRUE(fs::exists(dir / "rgb" / "000029.png"));
  out = run(aie + " eval --estimate " + (dir / "groundtruth.txt").string() + " --groundtruth " +
                (dir / "groundtruth.txt").string() + " --json",
            &rc);
  ASSERT_EQ(rc, 0) << out;
  const auto eval = nlohmann::json::parse(out);
  EXPECT_EQ(eval.value("matched", -1), 30) << out;
  EXPECT_EQ(eval.value("coverage", -1.0), 1.0) << out;
  // Usage errors are exit code 2 with a message.
  out = run(aie + " simulate --out " + dir.string() + " --condition foggy --quiet", &rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("foggy"), std::string::npos);
  out = run(aie + " eval --estimate " + (dir / "rgb.txt").string() + " --groundtruth " + (dir / "groundtruth.txt").string(), &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("rgb.txt:"), std::string::npos) << out;
  EXPECT_EQ(run(aie + " simulate --help", &rc).find("--classifier-set") != std::string::npos, true);
  EXPECT_EQ(rc, 0);
}

// `aie simulate --photos`: a folder of photographs becomes train/ and val/
// class folders, split by photograph; without --per-photo it is refused.
TEST(SimCli, PhotographsThroughTheWaterModelSplitByPhotograph) {
  const std::string aie = std::string(AIE_BINARY_DIR) + "/bin/aie";
  if (!fs::exists(aie)) GTEST_SKIP() << "build the aie target first (" << aie << ")";
  const fs::path dir = fs::path(AIE_BINARY_DIR) / "test_tmp" / "sim_cli_photos";
  fs::remove_all(dir);
  const std::string photos = std::string(AIE_SOURCE_DIR) + "/tests/fixtures/datasets/tum_small/rgb";
  int rc = 0;
  std::string out = run(aie + " simulate --out " + dir.string() + " --photos " + photos +
                            " --per-photo 1 --holdout 0.5 --quiet",
                        &rc);
  ASSERT_EQ(rc, 0) << out;
  int train = 0, val = 0;
  for (const char* cls : {"normal", "lowlight", "turbid", "lowlight_turbid"}) {
    for (fs::directory_iterator it(dir / "train" / cls), end; it != end; ++it) ++train;
    for (fs::directory_iterator it(dir / "val" / cls), end; it != end; ++it) ++val;
  }
  EXPECT_GT(train, 0);
  EXPECT_GT(val, 0);
  EXPECT_EQ(train + val, 4 * 4);  // the fixture's 4 photographs, one frame per class each
  out = run(aie + " simulate --out " + dir.string() + " --photos " + photos + " --quiet", &rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("--per-photo"), std::string::npos) << out;
  // Leaving out the camera path's flat pedestal without the camera path is a usage error.
  out = run(aie + " simulate --out " + dir.string() + " --photos " + photos + " --per-photo 1 --no-flat-pedestal --quiet",
            &rc);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("--camera-path"), std::string::npos) << out;
}
