// `aie classify` and `aie train-classifier` as a user runs them (label e2e):
// exit codes, JSON records, accuracy over class subfolders.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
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

// One JSON document per non-empty line (throws, failing the test, on a line that is not JSON).
std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> records;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    if (!line.empty()) records.push_back(nlohmann::json::parse(line));
  return records;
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
  int images = 0, summaries = 0;
  for (const auto& record : json_lines(r.out)) {
    if (record.contains("path")) {
      ++images;
      EXPECT_TRUE(record.contains("truth")) << record;
      // Every record has all four probabilities.
      for (const auto& l : aie::aquavisnet::labels())
        EXPECT_TRUE(record.value("probabilities", nlohmann::json::object()).contains(l)) << l << " in " << record;
    } else {
      ++summaries;
      EXPECT_TRUE(record.contains("accuracy")) << record;
      EXPECT_TRUE(record.contains("confusion_rows_true_columns_predicted")) << record;
    }
  }
  EXPECT_EQ(images, 8) << r.out;
  EXPECT_EQ(summaries, 1) << r.out;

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
