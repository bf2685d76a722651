// reverse_sequence on the small TUM fixture (with a labels.txt added): frame
// k of the output is frame n-1-k of the input (the same pixels), the ground
// truth and the labels are mirrored with it on the output's clock, and bad
// input (no ground truth, an output folder that exists) is refused, naming
// the file, with nothing half-written left behind.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aie/eval/trajectory.hpp"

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

std::string slurp(const fs::path& file) {
  std::ifstream in(file);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Exit status of reverse_sequence; its output goes to `log`.
int run(const fs::path& sequence, const fs::path& out, const fs::path& log) {
  const std::string command = std::string(REVERSE_SEQUENCE_EXE) + " --sequence " + sequence.string() + " --out " +
                              out.string() + " > " + log.string() + " 2>&1";
  return WEXITSTATUS(std::system(command.c_str()));
}

// The fixture copied into `dir` with a labels.txt of the benchmark's format.
fs::path labelled_copy(const fs::path& dir) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy(kFixture, dir, fs::copy_options::recursive);
  std::ofstream labels(dir / "labels.txt");
  labels << "# timestamp class lowlight_level turbidity_level\n";
  const char* classes[] = {"normal", "lowlight", "turbid", "lowlight_turbid"};
  for (size_t k = 0; k < rows(kFixture / "rgb.txt").size(); ++k)
    labels << rows(kFixture / "rgb.txt")[k][0] << ' ' << classes[k % 4] << " 0." << k << " 0.5\n";
  return dir;
}

TEST(ReverseSequence, PlaysTheFramesTheGroundTruthAndTheLabelsBackwards) {
  const fs::path tmp = fs::path(::testing::TempDir()) / "reverse_sequence";
  const fs::path sequence = labelled_copy(tmp / "tum_small");
  const fs::path out = tmp / "reversed";
  fs::remove_all(out);
  ASSERT_EQ(run(sequence, out, tmp / "run.log"), 0) << slurp(tmp / "run.log");

  const auto frames_in = rows(sequence / "rgb.txt"), frames_out = rows(out / "rgb.txt");
  const auto truth_in = aie::eval::read_tum((sequence / "groundtruth.txt").string());
  const auto truth_out = aie::eval::read_tum((out / "groundtruth.txt").string());
  const auto labels_in = rows(sequence / "labels.txt"), labels_out = rows(out / "labels.txt");
  const size_t n = frames_in.size();
  ASSERT_EQ(frames_out.size(), n);
  ASSERT_EQ(truth_out.size(), truth_in.size());
  ASSERT_EQ(labels_out.size(), n);
  const double t_last = std::stod(frames_in.back()[0]);
  for (size_t k = 0; k < n; ++k) {
    const size_t src = n - 1 - k;
    EXPECT_NEAR(std::stod(frames_out[k][0]), t_last - std::stod(frames_in[src][0]), 1e-6);
    const cv::Mat a = cv::imread((out / frames_out[k][1]).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat b = cv::imread((sequence / frames_in[src][1]).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(a.empty());
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0) << "frame " << k;
  }
  for (size_t k = 0; k < truth_in.size(); ++k) {
    const auto& p = truth_out.poses[k];
    const auto& q = truth_in.poses[truth_in.size() - 1 - k];
    EXPECT_NEAR(p.timestamp, t_last - q.timestamp, 1e-6);
    EXPECT_LT((p.t - q.t).norm(), 1e-8) << "pose " << k;
    EXPECT_LT(p.q.angularDistance(q.q), 1e-8) << "pose " << k;
  }
  for (size_t k = 0; k < n; ++k) {
    const auto& l = labels_out[k];
    const auto& m = labels_in[n - 1 - k];
    EXPECT_NEAR(std::stod(l[0]), t_last - std::stod(m[0]), 1e-6);
    EXPECT_EQ(std::vector<std::string>(l.begin() + 1, l.end()), std::vector<std::string>(m.begin() + 1, m.end()))
        << "label " << k;  // the class and both levels kept
  }
  EXPECT_TRUE(fs::exists(out / "camera.yaml"));

  // A second run into the same folder would mix two sequences: refused.
  EXPECT_EQ(run(sequence, out, tmp / "again.log"), 1);
  EXPECT_NE(slurp(tmp / "again.log").find(out.string() + ": exists"), std::string::npos) << slurp(tmp / "again.log");
  fs::remove_all(tmp);
}

TEST(ReverseSequence, BadInputIsRefusedNamingTheFileAndLeavesNoOutput) {
  const fs::path tmp = fs::path(::testing::TempDir()) / "reverse_sequence_bad";
  const fs::path out = tmp / "reversed";

  fs::path sequence = labelled_copy(tmp / "tum_small");
  fs::remove(sequence / "groundtruth.txt");
  EXPECT_EQ(run(sequence, out, tmp / "run.log"), 1);
  std::string log = slurp(tmp / "run.log");
  EXPECT_NE(log.find("tum_small: no groundtruth.txt"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));

  // A malformed label is found after every frame is written: the half-made
  // output is removed.
  sequence = labelled_copy(tmp / "tum_small");
  std::ofstream(sequence / "labels.txt", std::ios::app) << "0.300000\n";
  EXPECT_EQ(run(sequence, out, tmp / "run.log"), 1);
  log = slurp(tmp / "run.log");
  EXPECT_NE(log.find("labels.txt:6: expected 'timestamp class ...'"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
  fs::remove_all(tmp);
}

}  // namespace
