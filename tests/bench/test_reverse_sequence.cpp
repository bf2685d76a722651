// reverse_sequence on the small TUM fixture: frame k of the output is frame
// n-1-k of the input (the same pixels), the ground truth is reversed with it
// on the output's clock, and an existing output folder is refused.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace fs = std::filesystem;

namespace {

const fs::path kFixture = fs::path(AIE_SOURCE_DIR) / "tests/fixtures/datasets/tum_small";

std::vector<std::vector<std::string>> rows(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::vector<std::string>> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::vector<std::string> row;
    for (std::string f; fields >> f;) row.push_back(f);
    out.push_back(row);
  }
  return out;
}

int run(const std::string& args, const fs::path& log) {
  const std::string command = std::string(REVERSE_SEQUENCE_EXE) + " " + args + " > " + log.string() + " 2>&1";
  return WEXITSTATUS(std::system(command.c_str()));
}

TEST(ReverseSequence, PlaysTheFramesAndTheGroundTruthBackwards) {
  const fs::path out = fs::path(::testing::TempDir()) / "reverse_sequence_tum_small";
  fs::remove_all(out);
  ASSERT_EQ(run("--sequence " + kFixture.string() + " --out " + out.string(), out.string() + ".log"), 0);

  const auto frames_in = rows(kFixture / "rgb.txt"), frames_out = rows(out / "rgb.txt");
  const auto truth_in = rows(kFixture / "groundtruth.txt"), truth_out = rows(out / "groundtruth.txt");
  ASSERT_EQ(frames_out.size(), frames_in.size());
  ASSERT_EQ(truth_out.size(), truth_in.size());
  const size_t n = frames_in.size();
  for (size_t k = 0; k < n; ++k) {
    EXPECT_NEAR(std::stod(frames_out[k][0]), k / 20.0, 1e-9);
    const cv::Mat a = cv::imread((out / frames_out[k][1]).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat b = cv::imread((kFixture / frames_in[n - 1 - k][1]).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(a.empty());
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0) << "frame " << k;
    EXPECT_NEAR(std::stod(truth_out[k][0]), k / 20.0, 1e-9);
    const std::vector<std::string> pose_out(truth_out[k].begin() + 1, truth_out[k].end());
    const std::vector<std::string> pose_in(truth_in[n - 1 - k].begin() + 1, truth_in[n - 1 - k].end());
    EXPECT_EQ(pose_out, pose_in) << "pose " << k;
  }
  EXPECT_TRUE(fs::exists(out / "camera.yaml"));

  // A second run into the same folder would mix two sequences: refused.
  const fs::path log = out.string() + ".again.log";
  EXPECT_EQ(run("--sequence " + kFixture.string() + " --out " + out.string(), log), 1);
  std::ifstream in(log);
  const std::string message((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(message.find("exists"), std::string::npos) << message;
  fs::remove_all(out);
}

}  // namespace
