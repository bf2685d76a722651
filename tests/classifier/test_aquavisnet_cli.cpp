// `aie classify` and `aie train-classifier` as a user runs them (label e2e):
// exit codes, JSON records, accuracy over class subfolders.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "aie/aquavisnet/model.hpp"
#include "aie/aquavisnet/onnx_io.hpp"
#include "test_images.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kAie = std::string(AIE_BINARY_DIR) + "/bin/aie";

struct CliResult {
  int code = -1;
  std::string out;
};

CliResult run(const std::string& args) {
  CliResult r;
  FILE* p = ::popen((kAie + " " + args + " 2>/dev/null").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

int count_of(const std::string& hay, const std::string& needle) {
  int n = 0;
  for (size_t pos = hay.find(needle); pos != std::string::npos; pos = hay.find(needle, pos + 1)) ++n;
  return n;
}

}  // namespace

TEST(AquaVisNetCli, ClassifyWritesOneJsonRecordPerImageAndTheAccuracy) {
  if (!fs::exists(kAie)) GTEST_SKIP() << kAie << " not built";
  const fs::path dir = fs::temp_directory_path() / ("aie_classify_cli_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  for (const auto& l : aie::aquavisnet::labels()) {
    fs::create_directories(dir / "set" / l);
    for (int i = 0; i < 2; ++i)
      cv::imwrite((dir / "set" / l / (std::to_string(i) + ".png")).string(),
                  aie::test::degrade(aie::test::synthetic_scene(static_cast<uint64_t>(i)), l, i));
  }
  aie::aquavisnet::write_onnx(aie::aquavisnet::random_weights(3), (dir / "m.onnx").string());
  const CliResult r = run("classify --input " + (dir / "set").string() + " --model " + (dir / "m.onnx").string() + " --json");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(count_of(r.out, "\"path\":"), 8) << r.out;
  EXPECT_EQ(count_of(r.out, "\"truth\":"), 8) << r.out;
  EXPECT_EQ(count_of(r.out, "\"lowlight_turbid\":"), 8) << r.out;  // every record has all four probabilities
  EXPECT_EQ(count_of(r.out, "\"accuracy\":"), 1) << r.out;
  EXPECT_EQ(count_of(r.out, "\"confusion_rows_true_columns_predicted\":"), 1) << r.out;

  EXPECT_EQ(run("classify --input " + (dir / "nothing_here").string()).code, 1);
  EXPECT_EQ(run("classify --input " + (dir / "set").string() + " --model " + (dir / "missing.onnx").string()).code, 1);
  EXPECT_EQ(run("classify --no-such-flag").code, 2);
  EXPECT_EQ(run("classify --help").code, 0);
  EXPECT_EQ(run("train-classifier --help").code, 0);
  EXPECT_EQ(run("train-classifier --data " + (dir / "nothing_here").string() + " --out " + (dir / "x.onnx").string() +
                " --quiet").code,
            1);
  fs::remove_all(dir);
}
