// host/benchmark's pieces on real files: the shared sequences' README (the
// stored ORB-SLAM3 figures), their labels.txt, and the refusals of bad files.
#include "aie/benchmark/benchmark.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>

#include <boost/filesystem.hpp>

namespace fs = boost::filesystem;
using namespace aie::benchmark;

namespace {

const fs::path kSequences = fs::path(AIE_SHARED_DATA_DIR) / "sequences";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::path(AIE_BINARY_DIR) / "test_benchmark" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(BenchmarkReference, ReadsTheStoredOrbSlam3FiguresOfTheSharedSequences) {
  const fs::path readme = kSequences / "README.md";
  if (!fs::is_regular_file(readme)) GTEST_SKIP() << "shared data not found: " << readme;
  const auto rows = read_reference_table(readme.string());
  ASSERT_EQ(rows.size(), 6u);
  const auto& normal = rows.at("I_normal");
  ASSERT_TRUE(normal.ate_mm && normal.tracked_pct);
  EXPECT_DOUBLE_EQ(*normal.ate_mm, 2.1);
  EXPECT_DOUBLE_EQ(*normal.tracked_pct, 99.7);
  EXPECT_EQ(normal.maps, "1");
  EXPECT_DOUBLE_EQ(*rows.at("II_dynamic").tracked_pct, 50);  // "~50%"
  EXPECT_EQ(rows.at("II_dynamic").maps, "1–2");
  // The other table of that README (folder | water) has no ATE column and is not taken.
  EXPECT_EQ(rows.count("clear"), 0u);
}

TEST(BenchmarkReference, RefusesAFileWithoutATableAndARowWithMissingCells) {
  const fs::path d = scratch("reference");
  std::ofstream((d / "none.md").string()) << "# results\n\n| folder | water |\n|---|---|\n| a | clear |\n";
  EXPECT_NE(error_of([&] { read_reference_table((d / "none.md").string()); }).find("none.md: no results table"),
            std::string::npos);
  std::ofstream((d / "short.md").string()) << "| sequence | ATE RMS (mm) | tracked |\n|---|---|---|\n| a | 2.0 |\n";
  EXPECT_NE(error_of([&] { read_reference_table((d / "short.md").string()); }).find("short.md:3: the row has 2 cells"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_reference_table((d / "absent.md").string()); }).find("absent.md: cannot read"),
            std::string::npos);
}

TEST(BenchmarkLabels, ScoresARunsLabelsAgainstTheSequencesPerClass) {
  const fs::path labels = kSequences / "II_dynamic" / "labels.txt";
  if (!fs::is_regular_file(labels)) GTEST_SKIP() << "shared data not found: " << labels;
  const auto truth = read_labels(labels.string());
  ASSERT_EQ(truth.size(), 600u);
  // A classifier that says "normal" everywhere is right on the normal frames only.
  std::vector<std::pair<double, std::string>> all_normal;
  for (const auto& [t, cls] : truth) all_normal.emplace_back(t + 0.001, "normal");
  const auto a = label_accuracy(truth, all_normal);
  ASSERT_EQ(a.per_class.size(), 4u);
  EXPECT_EQ(a.per_class.at("normal").first, a.per_class.at("normal").second);
  EXPECT_EQ(a.per_class.at("turbid").first, 0);
  int total = 0;
  for (const auto& [cls, rt] : a.per_class) total += rt.second;
  EXPECT_EQ(total, 600);
  // The truth itself scores 100%; frames with no truth within 20 ms are not counted.
  EXPECT_DOUBLE_EQ(label_accuracy(truth, truth).overall(), 1.0);
  EXPECT_TRUE(std::isnan(label_accuracy(truth, {{1000.0, "normal"}}).overall()));
}

TEST(BenchmarkLabels, RefusesAnUnknownClassNamingTheLine) {
  const fs::path d = scratch("labels");
  std::ofstream((d / "labels.txt").string()) << "# timestamp class\n0.0 normal 0 0\n0.05 foggy 0 0\n";
  EXPECT_NE(error_of([&] { read_labels((d / "labels.txt").string()); }).find("labels.txt:3: unknown class 'foggy'"),
            std::string::npos);
}

// A bad labels.txt is found before the first run, not after hours of them.
TEST(BenchmarkLabels, ABadLabelsFileStopsTheBenchmarkBeforeAnyRun) {
  const fs::path d = scratch("bad_labels");
  fs::create_directories(d / "seq");
  std::ofstream((d / "seq" / "video.mp4").string()) << "not a video";
  std::ofstream((d / "seq" / "labels.txt").string()) << "0.0 normal\n0.05 hazy\n";
  Options o;
  o.sequences_dir = d.string();
  o.out_dir = (d / "out").string();
  o.runs = 1;
  o.quiet = true;
  EXPECT_NE(error_of([&] { run_benchmark(o); }).find("labels.txt:2: unknown class 'hazy'"), std::string::npos);
  EXPECT_FALSE(fs::exists(d / "out" / "runs"));
}

TEST(BenchmarkSequences, FindsVideoAndTumSequencesAndRefusesUnknownNames) {
  const fs::path d = scratch("sequences");
  fs::create_directories(d / "b_video");
  std::ofstream((d / "b_video" / "video.mp4").string()) << "x";
  std::ofstream((d / "b_video" / "labels.txt").string()) << "0 normal\n";
  fs::create_directories(d / "a_tum");
  std::ofstream((d / "a_tum" / "rgb.txt").string()) << "0 rgb/0.png\n";
  fs::create_directories(d / "notes");
  const auto all = find_sequences(d.string());
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].name, "a_tum");
  EXPECT_EQ(all[0].dataset, (d / "a_tum").string());
  EXPECT_EQ(all[1].dataset, (d / "b_video" / "video.mp4").string());
  EXPECT_FALSE(all[1].labels.empty());
  EXPECT_EQ(find_sequences(d.string(), {"b_video"}).size(), 1u);
  EXPECT_NE(error_of([&] { find_sequences(d.string(), {"c"}); }).find("no sequence 'c'"), std::string::npos);
  EXPECT_NE(error_of([&] { find_sequences((d / "notes").string()); }).find("no sequences"), std::string::npos);
}

TEST(BenchmarkSpread, IsTheMedianAndRangeWithoutNaNs) {
  const Spread s = spread({3.0, NAN, 1.0, 2.0, 10.0});
  EXPECT_EQ(s.count, 4);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 10.0);
  EXPECT_EQ(spread({NAN}).count, 0);
}
