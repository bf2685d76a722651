#include "aie/experiment/experiment.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <boost/filesystem.hpp>

#include "aie/host/json.hpp"
#include "aie/sim/simulate.hpp"

namespace fs = boost::filesystem;

namespace aie::experiment {

std::vector<Row> run_experiment(const Options& o) {
  const fs::path out = o.out_dir;
  fs::create_directories(out);
  std::vector<Row> rows;
  for (const auto& cond : o.conditions) {
    aie::sim::SimulateOptions so;
    so.out_dir = (out / "sequences" / cond).string();
    so.condition = cond;
    so.trajectory.shape = o.trajectory;
    so.trajectory.frames = o.frames;
    so.seed = o.seed;
    if (!o.quiet) std::cerr << "simulating " << cond << " (" << so.trajectory.frames << " frames)\n";
    aie::sim::simulate_sequence(so);
    for (const auto& mission : o.missions) {
      aie::pipeline::RunOptions ro;
      ro.mission = mission;
      ro.dataset = so.out_dir;
      ro.out_dir = (out / "runs" / (cond + "__" + mission)).string();
      ro.deterministic = true;
      ro.quiet = o.quiet;
      ro.progress = o.progress;
      ro.plugin_paths = o.plugin_paths;
      if (!o.quiet) std::cerr << "running " << mission << " on " << cond << '\n';
      rows.push_back(Row{cond, mission, aie::pipeline::run(ro)});
    }
  }
  std::ofstream((out / "results.md").string()) << markdown_table(rows);
  std::ofstream((out / "results.json").string()) << to_json(rows) << '\n';
  return rows;
}

std::string markdown_row(const Row& row) {
  const auto& s = row.run;
  std::ostringstream md;
  md << std::fixed << "| " << row.condition << " | " << row.mission << " | ";
  if (s.init_time_s >= 0)
    md << std::setprecision(2) << s.init_time_s;
  else
    md << "never";
  md << " | " << std::setprecision(1) << (s.frames_total ? 100.0 * s.frames_tracked / s.frames_total : 0.0) << "% ("
     << s.frames_posed_after_init << ") | " << s.keyframes << " | " << s.map_points << " | ";
  if (s.has_ate)
    md << std::setprecision(2) << 1000 * s.ate.ate.rms << " | " << std::setprecision(3)
       << 100.0 * s.ate.ate.rms / std::max(s.distance_travelled_m, 1e-9) << "% | ";
  else
    md << "— | — | ";
  if (s.has_ate && std::isfinite(s.ate.scale_drift))
    md << std::setprecision(2) << s.ate.scale_drift << " | ";
  else
    md << "— | ";
  md << std::setprecision(1) << s.fps << " |\n";
  return md.str();
}

std::string markdown_table(const std::vector<Row>& rows) {
  std::string md =
      "| condition | mission | init (s) | tracked (of them posed after init) | keyframes | map points | ATE RMS (mm) "
      "| ATE / distance | scale drift | fps |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) md += markdown_row(r);
  return md;
}

std::string to_json(const std::vector<Row>& rows) {
  std::vector<std::string> records;
  for (const auto& r : rows)
    records.push_back("{\"condition\":" + aie::host::json_escape(r.condition) + ",\"run\":" + r.run.metrics_json + "}");
  return aie::host::JsonObject().add("results", records).str();
}

}  // namespace aie::experiment
