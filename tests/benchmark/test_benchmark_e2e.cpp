// `aie benchmark` end to end, short: one shared sequence (H.264 video, as an
// ROV records), both missions, 150 frames, threaded; the table has our rows
// with ATE, window error and label accuracy, and ORB-SLAM3's stored row.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

namespace fs = boost::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p.string());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(BenchmarkE2E, BothMissionsOnASharedSequenceBesideOrbSlam3) {
  const fs::path seqs = fs::path(AIE_SHARED_DATA_DIR) / "sequences";
  if (!fs::is_regular_file(seqs / "II_normal" / "video.mp4")) GTEST_SKIP() << "shared data not found: " << seqs;
  const fs::path out = fs::path(AIE_BINARY_DIR) / "test_benchmark_e2e";
  fs::remove_all(out);
  const std::string cmd = std::string(AIE_BINARY_DIR) + "/bin/aie benchmark --sequences " + seqs.string() +
                          " --only II_normal --missions baseline,default --runs 1 --frames 150 --quiet --out " +
                          out.string() + " > " + (out.string() + ".stdout");
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string md = slurp(out / "results.md");
  EXPECT_EQ(md, slurp(fs::path(out.string() + ".stdout")));
  EXPECT_NE(md.find("| II_normal | baseline | 1 | "), std::string::npos) << md;
  EXPECT_NE(md.find("| II_normal | default | 1 | "), std::string::npos) << md;
  EXPECT_NE(md.find("| II_normal | ORB-SLAM3 (stored) | — | 2.4 |"), std::string::npos) << md;
  // The adaptive mission's labels are scored against labels.txt (all normal here).
  EXPECT_NE(md.find("normal "), std::string::npos) << md;
  const auto results = nlohmann::json::parse(slurp(out / "results.json"));
  ASSERT_FALSE(results.value("cells", nlohmann::json::array()).empty()) << results;
  for (const auto& cell : results["cells"])
    for (const auto& run : cell.at("runs")) EXPECT_TRUE(run.contains("window_rms_median_mm")) << run;
  EXPECT_TRUE(fs::is_regular_file(out / "runs" / "II_normal__default__1" / "metrics.json"));
  // A name that is not there is refused with the folder named, and a non-zero exit.
  const std::string bad = std::string(AIE_BINARY_DIR) + "/bin/aie benchmark --sequences " + seqs.string() +
                          " --only nowhere --runs 1 --quiet --out " + out.string() + " 2> " + out.string() + ".err";
  EXPECT_NE(std::system(bad.c_str()), 0);
  EXPECT_NE(slurp(fs::path(out.string() + ".err")).find("no sequence 'nowhere'"), std::string::npos);
}

// The front end does no harm in clear water it was not trained on: on the
// independent clear loop the classifier calls some frames lowlight or turbid,
// and the fusion's checks (confidence, brightness, contrast) must hold every
// one of them back, so that the SLAM sees the frames the baseline sees and,
// deterministic, makes the same trajectory.
TEST(BenchmarkE2E, TheAdaptiveMissionLeavesUnseenClearWaterAlone) {
  const fs::path seqs = fs::path(AIE_SHARED_DATA_DIR) / "sequences";
  if (!fs::is_regular_file(seqs / "I_normal" / "video.mp4")) GTEST_SKIP() << "shared data not found: " << seqs;
  const fs::path out = fs::path(AIE_BINARY_DIR) / "test_benchmark_e2e_clear";
  fs::remove_all(out);
  const std::string cmd = std::string(AIE_BINARY_DIR) + "/bin/aie benchmark --sequences " + seqs.string() +
                          " --only I_normal --missions baseline,default --runs 1 --deterministic --quiet --out " +
                          out.string() + " > " + (out.string() + ".stdout");
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::istringstream frames(slurp(out / "runs" / "I_normal__default__1" / "frames.csv"));
  const auto split = [](const std::string& row) {
    std::vector<std::string> cells;
    std::istringstream in(row);
    for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
    return cells;
  };
  std::string line;
  ASSERT_TRUE(std::getline(frames, line));
  const std::vector<std::string> header = split(line);
  const auto column = [&](const std::string& name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const size_t label_col = column("label"), chain_col = column("chain");
  ASSERT_LT(chain_col, header.size());
  ASSERT_LT(label_col, header.size());
  int rows = 0, not_normal = 0, enhanced = 0;
  while (std::getline(frames, line)) {
    const std::vector<std::string> cells = split(line);
    ASSERT_GT(cells.size(), chain_col);
    ++rows;
    if (cells[label_col] != "normal") ++not_normal;
    if (cells[chain_col] != "none") ++enhanced;
  }
  EXPECT_EQ(rows, 600);
  std::cout << "I_normal: " << not_normal << " of " << rows << " frames labelled other than normal, " << enhanced
            << " enhanced\n";
  EXPECT_EQ(enhanced, 0);
  EXPECT_EQ(slurp(out / "runs" / "I_normal__default__1" / "trajectory.txt"),
            slurp(out / "runs" / "I_normal__baseline__1" / "trajectory.txt"));
}
