// host/experiment's table and JSON from run summaries: the figures each
// column shows, the dashes of a run without them, and the judging of loops
// and merges against the truth, false ones included.
#include "aie/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace aie::experiment;

namespace {

Row tracked_row() {
  Row r{"turbid_B", "default", {}, {}};
  auto& s = r.run;
  s.init_time_s = 0.25;
  s.frames_total = 200;
  s.frames_tracked = 180;
  s.frames_posed_after_init = 7;
  s.keyframes = 12;
  s.map_points = 3400;
  s.has_ate = true;
  s.ate.ate.rms = 0.0123;
  s.distance_travelled_m = 2.0;
  s.ate.scale_drift = 1.05;
  s.fps = 31.24;
  s.frames_in_largest_map = 170;
  s.metrics_json = "{\"frames_total\":200}";
  return r;
}

}  // namespace

TEST(Experiment, ARowShowsEveryFigureOfATrackedRun) {
  EXPECT_EQ(markdown_row(tracked_row()),
            "| turbid_B | default | 0.25 | 90.0% (7) | 12 | 3400 | 12.30 | 0.615% | 1.05 | 31.2 | 85.0% | 0 / 0 | 0 / 0 |\n");
}

TEST(Experiment, ARunWithoutFiguresShowsDashes) {
  Row never{"lowlight_C", "baseline", {}, {}};
  never.run.frames_total = 50;
  EXPECT_EQ(markdown_row(never), "| lowlight_C | baseline | never | 0.0% (0) | 0 | 0 | — | — | — | 0.0 | 0.0% | 0 / 0 | 0 / 0 |\n");
  Row no_drift = tracked_row();
  no_drift.run.ate.scale_drift = NAN;
  EXPECT_EQ(markdown_row(no_drift),
            "| turbid_B | default | 0.25 | 90.0% (7) | 12 | 3400 | 12.30 | 0.615% | — | 31.2 | 85.0% | 0 / 0 | 0 / 0 |\n");
  Row empty{"normal", "baseline", {}, {}};
  EXPECT_EQ(markdown_row(empty), "| normal | baseline | never | 0.0% (0) | 0 | 0 | — | — | — | 0.0 | 0.0% | 0 / 0 | 0 / 0 |\n");
}

TEST(Experiment, TheTableHasOneLinePerRunUnderItsHeader) {
  const std::string md = markdown_table({tracked_row(), tracked_row()});
  EXPECT_EQ(md.rfind("| condition | mission | init (s) | tracked (of them posed after init) | keyframes | map points | "
                     "ATE RMS (mm) | ATE / distance | scale drift | fps | in largest map | loops true / false | merges true / "
                     "false |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
                     0),
            0u)
      << md;
  size_t lines = 0;
  for (char c : md) lines += c == '\n';
  EXPECT_EQ(lines, 4u);
}

TEST(Experiment, TheJsonHoldsEachRunsMetricsUnderItsCondition) {
  const std::string none = "{\"loops_true\":0,\"loops_false\":0,\"loops_unjudged\":0,\"merges_true\":0,"
                           "\"merges_false\":0,\"merges_unjudged\":0}";
  EXPECT_EQ(to_json({tracked_row()}),
            "{\"results\":[{\"condition\":\"turbid_B\",\"mission\":\"default\",\"places\":" + none +
                ",\"place_events\":[],\"run\":{\"frames_total\":200}}],\"places_by_condition\":{\"turbid_B\":" + none +
                "},\"places_by_mission\":{\"default\":" + none + "},\"places\":" + none +
                ",\"same_place_rule\":{\"min_shared_view\":0.05}}");
  EXPECT_EQ(to_json({}).rfind("{\"results\":[],", 0), 0u);
}

namespace {

// A made-up truth along the pool (x), 0.8 m above the floor, looking 30 deg
// from straight down towards +x: one pose every 0.05 s, 0.1 m apart.
aie::eval::Trajectory straight_truth() {
  aie::eval::Trajectory t;
  const double tilt = 30 * 3.141592653589793 / 180;
  Eigen::Matrix3d R;  // columns: camera x (right: -y), y (image down), z (forward and down)
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(2) = Eigen::Vector3d(std::sin(tilt), 0, -std::cos(tilt));
  R.col(1) = R.col(2).cross(R.col(0));
  for (int i = 0; i < 30; ++i) {
    aie::eval::StampedPose p;
    p.timestamp = 0.05 * i;
    p.t = Eigen::Vector3d(0.1 * i, 1.0, 0.8);
    p.q = Eigen::Quaterniond(R);
    t.poses.push_back(p);
  }
  return t;
}

const aie::eval::ViewCamera kCamera{615.37, 614.81, 317.85, 239.59, 640, 480};

aie::pipeline::PlaceEvent event_between(double t_query, double t_match) {
  aie::pipeline::PlaceEvent e;
  e.timestamp = t_query;
  e.match_timestamp = t_match;
  e.keyframe_id = 40;
  e.match_keyframe_id = 3;
  e.inliers = 77;
  return e;
}

}  // namespace

TEST(ExperimentPlaces, AnEventBetweenFarApartTruthPosesIsFalse) {
  // 2.5 m apart along the pool (frames 0 and 25): nothing of the view in common.
  const JudgedEvent j =
      judge_event("loop", event_between(1.25, 0.0), straight_truth(), kCamera, simulator_floor());
  EXPECT_EQ(j.verdict, Verdict::false_place);
  EXPECT_NEAR(j.place.centre_distance_m, 2.5, 1e-9);
  EXPECT_EQ(j.place.shared_view, 0.0);
}

TEST(ExperimentPlaces, AnEventBetweenNearbyTruthPosesIsTrue) {
  const JudgedEvent j =
      judge_event("merge", event_between(0.10, 0.0), straight_truth(), kCamera, simulator_floor());
  EXPECT_EQ(j.verdict, Verdict::same_place);
  EXPECT_NEAR(j.place.centre_distance_m, 0.2, 1e-9);
  EXPECT_GT(j.place.shared_view, 0.5);
}

TEST(ExperimentPlaces, AnEventWithoutItsTimesOrTruthIsUnjudged) {
  const auto truth = straight_truth();
  EXPECT_EQ(judge_event("loop", event_between(1.0, std::nan("")), truth, kCamera, simulator_floor()).verdict,
            Verdict::unjudged);
  EXPECT_EQ(judge_event("loop", event_between(9.0, 0.0), truth, kCamera, simulator_floor()).verdict,
            Verdict::unjudged);  // after the truth ends
}

TEST(ExperimentPlaces, TheRowsCountAndTheTablesNameFalseEvents) {
  Row r = tracked_row();
  r.run.loop_events = {event_between(0.10, 0.0), event_between(1.25, 0.0)};
  r.run.merge_events = {event_between(0.15, 0.05)};
  r.places = judge_events(r.run, straight_truth(), kCamera, simulator_floor());
  ASSERT_EQ(r.places.size(), 3u);
  EXPECT_EQ(r.places[0].kind, "loop");
  EXPECT_EQ(r.places[2].kind, "merge");
  const PlaceCounts c = count_places(r.places);
  EXPECT_EQ(c.loops_true, 1);
  EXPECT_EQ(c.loops_false, 1);
  EXPECT_EQ(c.merges_true, 1);
  EXPECT_EQ(c.merges_false, 0);
  EXPECT_NE(markdown_row(r).find("| 85.0% | 1 / 1 | 1 / 0 |\n"), std::string::npos) << markdown_row(r);
  const std::string md = markdown_places({r, tracked_row()});
  EXPECT_NE(md.find("| turbid_B | 1 | 1 | 1 | 0 | 0 |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| mission default | 1 | 1 | 1 | 0 | 0 |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("- FALSE loop: turbid_B, default, keyframe 40 (t 1.25 s) with 3 (t 0.00 s), 77 inliers, true "
                    "centres 2.500 m apart"),
            std::string::npos)
      << md;
  const std::string json = to_json({r});
  EXPECT_NE(json.find("\"verdict\":\"false\""), std::string::npos);
  EXPECT_NE(json.find("\"places\":{\"loops_true\":1,\"loops_false\":1,\"loops_unjudged\":0,\"merges_true\":1,"),
            std::string::npos)
      << json;
}
