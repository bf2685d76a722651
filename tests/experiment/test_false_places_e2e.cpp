// No false loop and no false merge from the shipped missions: `aie
// experiment`'s every condition with `baseline` and `default`, on a seed
// other than the ones the same-place rule was set on (1-3), each loop and
// merge judged against the simulator's truth. A false loop bends the map
// onto a place it never saw, which is worse than a loop missed.
#include "aie/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <boost/filesystem.hpp>

namespace fs = boost::filesystem;

namespace {

// Every event of the rows, judged and none false; how many were judged.
int expect_no_false_place(const std::vector<aie::experiment::Row>& rows) {
  int judged = 0;
  for (const auto& r : rows)
    for (const auto& e : r.places) {
      EXPECT_NE(e.verdict, aie::experiment::Verdict::false_place)
          << e.kind << " in " << r.mission << " on " << r.condition << ": keyframe " << e.event.keyframe_id
          << " with " << e.event.match_keyframe_id << ", " << e.event.inliers << " inliers, true centres "
          << e.place.centre_distance_m << " m apart, shared view " << e.place.shared_view;
      EXPECT_NE(e.verdict, aie::experiment::Verdict::unjudged) << e.kind << " on " << r.condition << ": " << e.why;
      judged += e.verdict == aie::experiment::Verdict::same_place;
    }
  return judged;
}

aie::experiment::Options options(const std::string& name) {
  aie::experiment::Options o;
  o.missions = {"baseline", "default"};
  o.seed = 4;
  o.out_dir = (fs::path(AIE_BINARY_DIR) / name).string();
  o.quiet = true;
  fs::remove_all(o.out_dir);
  return o;
}

}  // namespace

TEST(FalsePlacesE2E, NoConditionGivesAFalseLoopOrMergeInItsFirstTwoSeconds) {
  // The short runs the other experiment tests use: starts, losses and new
  // maps in every water, where a merge into a map of a few keyframes could
  // go wrong.
  aie::experiment::Options o = options("test_false_places_e2e_short");
  o.frames = 40;
  const auto rows = aie::experiment::run_experiment(o);
  ASSERT_EQ(rows.size(), o.conditions.size() * o.missions.size());
  expect_no_false_place(rows);
}

TEST(FalsePlacesE2E, ALapsLoopIsJudgedTrueFromTheMatchedKeyframesTime) {
  // One lap in clear water whose end closes a loop on its start (seed 2, the
  // loop of the rule's calibration): the run names the matched keyframe's
  // time, and the judge finds the two views sharing the floor.
  aie::experiment::Options o = options("test_false_places_e2e_lap");
  o.conditions = {"normal"};
  o.missions = {"baseline"};
  o.seed = 2;
  const auto rows = aie::experiment::run_experiment(o);
  ASSERT_EQ(rows.size(), 1u);
  ASSERT_FALSE(rows[0].run.loop_events.empty()) << "no loop closed: nothing judged";
  const auto& loop = rows[0].run.loop_events.front();
  EXPECT_LT(loop.match_timestamp, 2.0);  // the lap's start
  EXPECT_GT(loop.timestamp, 15.0);       // its end
  EXPECT_GE(expect_no_false_place(rows), 1);
}
