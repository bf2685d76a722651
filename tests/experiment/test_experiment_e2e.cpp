// `aie experiment`'s library end to end on one short simulated condition:
// the sequence, the run and the results files it leaves, judged again from
// them.
#include "aie/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <boost/filesystem.hpp>

namespace fs = boost::filesystem;

namespace {

std::string read(const fs::path& p) {
  std::ifstream f(p.string());
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

TEST(ExperimentE2E, SimulatesRunsAndWritesTheResults) {
  const fs::path out = fs::path(AIE_BINARY_DIR) / "test_experiment_e2e";
  fs::remove_all(out);
  aie::experiment::Options o;
  o.conditions = {"normal"};
  o.missions = {"baseline"};
  o.frames = 40;
  o.seed = 2;
  o.out_dir = out.string();
  o.quiet = true;
  const auto rows = aie::experiment::run_experiment(o);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].condition, "normal");
  EXPECT_EQ(rows[0].mission, "baseline");
  EXPECT_EQ(rows[0].run.frames_total, 40);
  EXPECT_TRUE(rows[0].run.has_ate);  // the simulator writes the ground truth
  EXPECT_TRUE(fs::is_regular_file(out / "sequences" / "normal" / "rgb.txt"));
  EXPECT_TRUE(fs::is_regular_file(out / "runs" / "normal__baseline" / "trajectory.txt"));
  EXPECT_EQ(read(out / "results.md"), aie::experiment::markdown_table(rows) + "\n" + aie::experiment::markdown_places(rows));
  EXPECT_EQ(read(out / "results.json"), aie::experiment::to_json(rows) + "\n");
  // Judged again from the files, with results.json and, as after a stop part
  // way, from the runs' metrics.json alone: the same places.
  const auto judged = aie::experiment::judge_experiment(out.string());
  ASSERT_EQ(judged.size(), 1u);
  EXPECT_EQ(judged[0].mission, "baseline");
  EXPECT_EQ(judged[0].run.frames_total, 40);
  EXPECT_EQ(aie::experiment::places_json(judged), aie::experiment::places_json(rows));
  fs::remove(out / "results.json");
  EXPECT_EQ(aie::experiment::places_json(aie::experiment::judge_experiment(out.string())),
            aie::experiment::places_json(rows));
  fs::remove_all(out / "runs");
  EXPECT_THROW(aie::experiment::judge_experiment(out.string()), std::runtime_error);
}
