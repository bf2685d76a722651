// End to end: `aie metrics --json` and `aie enhance-tables --json` as a user
// runs them, on synthetic images written to a temporary folder.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aie/metrics/metrics.hpp"

namespace fs = boost::filesystem;

namespace {

struct Output {
  int status;
  std::vector<std::string> lines;
};

Output run(const std::string& args) {
  const std::string cmd = std::string(AIE_BINARY_DIR) + "/bin/aie " + args + " 2>/dev/null";
  Output out{-1, {}};
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return out;
  char buf[4096];
  std::string line;
  while (fgets(buf, sizeof buf, pipe) != nullptr) {
    line += buf;
    if (!line.empty() && line.back() == '\n') {
      line.pop_back();
      out.lines.push_back(line);
      line.clear();
    }
  }
  out.status = pclose(pipe);
  return out;
}

// The number under `key` in a JSON record; NaN when the line is not JSON or has no such number.
double field(const std::string& json, const std::string& key) {
  const auto record = nlohmann::json::parse(json, nullptr, false);
  if (!record.is_object() || !record.contains(key) || !record[key].is_number()) return std::nan("");
  return record[key].get<double>();
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fs::unique_path("aie-cli-metrics-%%%%%%%%");
    fs::create_directories(dir_);
    cv::RNG rng(5);
    for (int i = 0; i < 2; ++i) {
      cv::Mat img(96, 128, CV_8UC3);
      rng.fill(img, cv::RNG::UNIFORM, 10 + 20 * i, 120 + 40 * i);
      const std::string path = (dir_ / ("img" + std::to_string(i) + ".png")).string();
      cv::imwrite(path, img);
      images_.push_back(img);
      paths_.push_back(path);
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::vector<cv::Mat> images_;
  std::vector<std::string> paths_;
};

}  // namespace

TEST_F(CliTest, MetricsJsonHasOneRecordPerImageWithTheLibraryValues) {
  const auto out = run("metrics --json " + dir_.string());
  ASSERT_EQ(out.status, 0);
  ASSERT_EQ(out.lines.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const std::string& rec = out.lines[i];
    EXPECT_EQ(nlohmann::json::parse(rec).value("path", ""), paths_[i]) << rec;
    const auto q = aie::metrics::measure(images_[i]);
    EXPECT_NEAR(field(rec, "uiqm"), q.uiqm, 1e-6);
    EXPECT_NEAR(field(rec, "uicm"), q.uicm, 1e-6);
    EXPECT_NEAR(field(rec, "uism"), q.uism, 1e-6);
    EXPECT_NEAR(field(rec, "uiconm"), q.uiconm, 1e-6);
    EXPECT_NEAR(field(rec, "uciqe"), q.uciqe, 1e-6);
    EXPECT_NEAR(field(rec, "brightness"), q.brightness, 1e-6);
  }
}

TEST_F(CliTest, MetricsReportsUnreadableInputsAndBadUsage) {
  EXPECT_NE(run("metrics " + (dir_ / "missing.png").string()).status, 0);
  std::ofstream(dir_ / "broken.png") << "not an image";
  EXPECT_NE(run("metrics " + (dir_ / "broken.png").string()).status, 0);
  EXPECT_EQ(WEXITSTATUS(run("metrics --block 1 " + dir_.string()).status), 2);
  EXPECT_EQ(WEXITSTATUS(run("metrics").status), 2);
  EXPECT_EQ(run("metrics --help").status, 0);
}

TEST_F(CliTest, EnhanceTablesPrintsBothTablesThroughThePlugins) {
  const auto out = run("enhance-tables --json --quiet --low-light " + dir_.string() + " --turbid " + dir_.string());
  ASSERT_EQ(out.status, 0);
  ASSERT_EQ(out.lines.size(), 7u);  // 4 rows of Table 2, 3 of Table 3
  EXPECT_NE(out.lines[3].find("SUB-CLAHE"), std::string::npos) << out.lines[3];
  EXPECT_NE(out.lines[6].find("DCP-UTI"), std::string::npos) << out.lines[6];
  for (const auto& l : out.lines) {
    EXPECT_EQ(field(l, "images"), 2.0) << l;
    EXPECT_TRUE(std::isfinite(field(l, "uiqm"))) << l;
  }
  // The original rows are the plain metrics of the inputs.
  const double mean_uiqm = (aie::metrics::uiqm(images_[0]).uiqm + aie::metrics::uiqm(images_[1]).uiqm) / 2;
  EXPECT_NEAR(field(out.lines[0], "uiqm"), mean_uiqm, 1e-6);
  EXPECT_NE(run("enhance-tables --quiet --low-light " + dir_.string() + " --clahe-param beta_b=3").status, 0);
}
