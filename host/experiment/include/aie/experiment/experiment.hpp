// `aie experiment`: the paper's comparison on simulated sequences. Every
// condition is simulated once, every mission runs on it deterministically,
// and each run is one row: initialisation, tracked share, keyframes, map
// points, ATE, scale drift, fps; as a Markdown table (the README's results)
// and JSON.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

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

struct Row {
  std::string condition, mission;
  aie::pipeline::RunSummary run;
};

// Simulates and runs everything, writes results.md and results.json in
// out_dir, and returns the rows in order (conditions, then missions). Throws
// what the simulator and aie run throw.
std::vector<Row> run_experiment(const Options& options);

// The table's header and one line per row; "—" where a run has no figure.
std::string markdown_table(const std::vector<Row>& rows);
std::string markdown_row(const Row& row);
// {"results": [{"condition": ..., "run": <metrics.json>}, ...]}
std::string to_json(const std::vector<Row>& rows);

}  // namespace aie::experiment
