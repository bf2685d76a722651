// `aie experiment`: the paper's comparison on simulated sequences. Every
// condition is simulated once, every mission runs on it deterministically,
// and each run is one row: initialisation, tracked share, keyframes, map
// points, ATE, scale drift, fps; as a Markdown table (the README's results)
// and JSON. Every loop closed and map merged is judged against the
// sequence's ground truth: the same place, or a false one
// (docs/design/0022-judging-places.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "aie/eval/same_place.hpp"
#include "aie/eval/trajectory.hpp"
#include "aie/pipeline/run.hpp"

namespace aie::experiment {

struct Options {
  std::vector<std::string> conditions = {"normal",   "lowlight_A", "lowlight_B",      "lowlight_C", "turbid_A",
                                         "turbid_B", "turbid_C",   "lowlight_turbid", "dynamic"};
  std::vector<std::string> missions = {"baseline", "default"};
  std::string trajectory = "loop";  // the simulator's shape: loop | lawnmower | figure8
  int frames = 400;                 // per sequence
  uint64_t seed = 1;                // the simulator's; the SLAM runs deterministic
  std::string out_dir;              // sequences/<condition>/, runs/<condition>__<mission>/, results.md, results.json
  std::vector<std::string> plugin_paths;
  bool quiet = false, progress = false;
};

// A loop or merge against the truth: "true" when the two keyframes' true
// views share the scene (eval::judge_same_place), "false" when they do not,
// "unjudged" when a keyframe's time or its truth is missing.
enum class Verdict { same_place, false_place, unjudged };
const char* verdict_name(Verdict v);  // "true", "false", "unjudged"

struct JudgedEvent {
  std::string kind;  // "loop" or "merge"
  aie::pipeline::PlaceEvent event;
  Verdict verdict = Verdict::unjudged;
  aie::eval::SamePlace place;  // when judged
  std::string why;             // when unjudged
};

struct PlaceCounts {
  int loops_true = 0, loops_false = 0, loops_unjudged = 0;
  int merges_true = 0, merges_false = 0, merges_unjudged = 0;
  PlaceCounts& operator+=(const PlaceCounts& o);
};

// The simulator's floor base plane (z = 0 of groundtruth.txt's world) is the
// scene the views are compared on; the pool is 3 m long, so no ray is longer.
aie::eval::SceneSurface simulator_floor();

JudgedEvent judge_event(const std::string& kind, const aie::pipeline::PlaceEvent& event,
                        const aie::eval::Trajectory& truth, const aie::eval::ViewCamera& camera,
                        const aie::eval::SceneSurface& surface, const aie::eval::SamePlaceRule& rule = {});
// Every loop, then every merge, of a run.
std::vector<JudgedEvent> judge_events(const aie::pipeline::RunSummary& run, const aie::eval::Trajectory& truth,
                                      const aie::eval::ViewCamera& camera, const aie::eval::SceneSurface& surface,
                                      const aie::eval::SamePlaceRule& rule = {});
PlaceCounts count_places(const std::vector<JudgedEvent>& events);

struct Row {
  std::string condition, mission;
  aie::pipeline::RunSummary run;
  std::vector<JudgedEvent> places;  // judge_events of the run
};

// Simulates and runs everything, writes results.md and results.json in
// out_dir, and returns the rows in order (conditions, then missions). Throws
// what the simulator and aie run throw.
std::vector<Row> run_experiment(const Options& options);

// Judges again the loops and merges of an experiment already run: out_dir's
// results.json (each run's metrics.json under its condition) against
// sequences/<condition>/'s truth and camera, with today's rule. The rows
// hold the condition, the mission (metrics.json's name), the events and the
// frame counts, not the rest of a summary. An experiment stopped part way
// (no results.json) is judged by the runs it finished (runs/*/metrics.json).
// Throws std::runtime_error for a folder with neither, or a sequence
// without its truth.
std::vector<Row> judge_experiment(const std::string& out_dir, const aie::eval::SamePlaceRule& rule = {});

// The table's header and one line per row; "—" where a run has no figure.
std::string markdown_table(const std::vector<Row>& rows);
std::string markdown_row(const Row& row);
// Loops and merges, true and false, per condition (its missions together),
// per mission (every condition) and in all; then one line per false or
// unjudged event (condition, mission, keyframes, inliers, truth distance).
std::string markdown_places(const std::vector<Row>& rows);
// {"results": [{"condition": ..., "mission": ..., "places": {...}, "run": <metrics.json>}, ...],
//  "places_by_condition": {...}, "places_by_mission": {...}, "places": {...}, "same_place_rule": {...}}
std::string to_json(const std::vector<Row>& rows);
// to_json without the runs' metrics: each run's condition, mission, counts
// and judged events, and the totals (--judge's places.json).
std::string places_json(const std::vector<Row>& rows);

}  // namespace aie::experiment
