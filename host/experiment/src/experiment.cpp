#include "aie/experiment/experiment.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include "aie/camera/pinhole_camera.hpp"
#include "aie/host/json.hpp"
#include "aie/sim/simulate.hpp"

namespace fs = boost::filesystem;

namespace aie::experiment {

const char* verdict_name(Verdict v) {
  switch (v) {
    case Verdict::same_place: return "true";
    case Verdict::false_place: return "false";
    default: return "unjudged";
  }
}

PlaceCounts& PlaceCounts::operator+=(const PlaceCounts& o) {
  loops_true += o.loops_true;
  loops_false += o.loops_false;
  loops_unjudged += o.loops_unjudged;
  merges_true += o.merges_true;
  merges_false += o.merges_false;
  merges_unjudged += o.merges_unjudged;
  return *this;
}

aie::eval::SceneSurface simulator_floor() {
  aie::eval::SceneSurface s;
  s.normal = Eigen::Vector3d::UnitZ();
  s.offset = 0;
  s.max_range_m = 4;
  return s;
}

JudgedEvent judge_event(const std::string& kind, const aie::pipeline::PlaceEvent& event,
                        const aie::eval::Trajectory& truth, const aie::eval::ViewCamera& camera,
                        const aie::eval::SceneSurface& surface, const aie::eval::SamePlaceRule& rule) {
  JudgedEvent j;
  j.kind = kind;
  j.event = event;
  const auto* a = aie::eval::pose_near(truth, event.timestamp);
  const auto* b = aie::eval::pose_near(truth, event.match_timestamp);
  if (std::isnan(event.match_timestamp)) {
    j.why = "the matched keyframe's time is unknown";
  } else if (!a || !b) {
    j.why = "no ground truth within 0.02 s of a keyframe";
  } else {
    j.place = aie::eval::judge_same_place(a->matrix(), b->matrix(), camera, surface, rule);
    j.verdict = j.place.same ? Verdict::same_place : Verdict::false_place;
  }
  return j;
}

std::vector<JudgedEvent> judge_events(const aie::pipeline::RunSummary& run, const aie::eval::Trajectory& truth,
                                      const aie::eval::ViewCamera& camera, const aie::eval::SceneSurface& surface,
                                      const aie::eval::SamePlaceRule& rule) {
  std::vector<JudgedEvent> out;
  for (const auto& e : run.loop_events) out.push_back(judge_event("loop", e, truth, camera, surface, rule));
  for (const auto& e : run.merge_events) out.push_back(judge_event("merge", e, truth, camera, surface, rule));
  return out;
}

PlaceCounts count_places(const std::vector<JudgedEvent>& events) {
  PlaceCounts c;
  for (const auto& e : events) {
    const bool loop = e.kind == "loop";
    int& n = e.verdict == Verdict::same_place    ? (loop ? c.loops_true : c.merges_true)
             : e.verdict == Verdict::false_place ? (loop ? c.loops_false : c.merges_false)
                                                 : (loop ? c.loops_unjudged : c.merges_unjudged);
    ++n;
  }
  return c;
}

namespace {

// The sequence's truth and camera, for judging its runs' loops and merges.
struct SequenceTruth {
  aie::eval::Trajectory poses;
  aie::eval::ViewCamera camera;
};

SequenceTruth read_sequence_truth(const fs::path& dir) {
  SequenceTruth t;
  t.poses = aie::eval::read_tum((dir / "groundtruth.txt").string());
  const auto cam = aie::camera::load_camera_yaml((dir / "camera.yaml").string());
  t.camera = {cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height};
  return t;
}

}  // namespace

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
    const SequenceTruth truth = read_sequence_truth(so.out_dir);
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
      Row row{cond, mission, aie::pipeline::run(ro), {}};
      row.places = judge_events(row.run, truth.poses, truth.camera, simulator_floor());
      if (!o.quiet)
        for (const auto& e : row.places)
          if (e.verdict != Verdict::same_place)
            std::cerr << (e.verdict == Verdict::false_place ? "FALSE " : "unjudged ") << e.kind << " in " << mission
                      << " on " << cond << ": keyframe " << e.event.keyframe_id << " with "
                      << e.event.match_keyframe_id << ", " << e.event.inliers << " inliers"
                      << (e.verdict == Verdict::false_place
                              ? ", true centres " + std::to_string(e.place.centre_distance_m) + " m apart"
                              : ": " + e.why)
                      << '\n';
      rows.push_back(std::move(row));
    }
  }
  std::ofstream((out / "results.md").string()) << markdown_table(rows) << '\n' << markdown_places(rows);
  std::ofstream((out / "results.json").string()) << to_json(rows) << '\n';
  return rows;
}

namespace {

double number_or_nan(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : std::nan("");
}

std::vector<aie::pipeline::PlaceEvent> read_events(const nlohmann::json& run, const char* list, const char* match_id,
                                                   const char* match_time) {
  std::vector<aie::pipeline::PlaceEvent> out;
  for (const auto& e : run.value(list, nlohmann::json::array())) {
    aie::pipeline::PlaceEvent p;
    p.timestamp = number_or_nan(e, "timestamp");
    p.keyframe_id = e.value("keyframe_id", uint64_t{0});
    p.match_keyframe_id = e.value(match_id, uint64_t{0});
    p.match_timestamp = number_or_nan(e, match_time);  // absent before the runs wrote it: unjudged
    p.match_timestamp_exact = e.value(std::string(match_time) + "_exact", false);
    p.inliers = e.value("inliers", 0);
    p.matches = e.value("matches", 0);
    p.scale = number_or_nan(e, "scale");
    out.push_back(p);
  }
  return out;
}

}  // namespace

std::vector<Row> judge_experiment(const std::string& out_dir, const aie::eval::SamePlaceRule& rule) {
  const fs::path out = out_dir;
  auto parse = [](const fs::path& path) {
    std::ifstream f(path.string());
    if (!f) throw std::runtime_error(path.string() + ": cannot be opened");
    try {
      return nlohmann::json::parse(f);
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(path.string() + ": " + e.what());
    }
  };
  nlohmann::json results;
  if (fs::exists(out / "results.json")) {
    results = parse(out / "results.json");
  } else if (fs::is_directory(out / "runs")) {
    // An experiment stopped part way: the runs it finished, each
    // runs/<condition>__<mission>/metrics.json, in name order.
    std::vector<fs::path> done;
    for (const auto& d : fs::directory_iterator(out / "runs"))
      if (fs::is_regular_file(d.path() / "metrics.json") && d.path().filename().string().find("__") != std::string::npos)
        done.push_back(d.path());
    std::sort(done.begin(), done.end());
    results["results"] = nlohmann::json::array();
    for (const auto& d : done) {
      const std::string name = d.filename().string();
      results["results"].push_back({{"condition", name.substr(0, name.find("__"))}, {"run", parse(d / "metrics.json")}});
    }
  } else {
    throw std::runtime_error((out / "results.json").string() + ": cannot be opened (and no runs/ folder)");
  }
  std::map<std::string, SequenceTruth> truths;
  std::vector<Row> rows;
  for (const auto& r : results.value("results", nlohmann::json::array())) {
    Row row;
    row.condition = r.value("condition", "");
    const auto& run = r.at("run");
    row.mission = r.value("mission", run.value("mission", ""));
    row.run.frames_total = run.value("frames_total", 0);
    row.run.frames_tracked = run.value("frames_tracked", 0);
    row.run.frames_in_largest_map = run.value("frames_in_largest_map", 0);
    row.run.maps = run.value("maps", 0);
    row.run.loop_events = read_events(run, "loop_events", "loop_keyframe_id", "loop_keyframe_timestamp");
    row.run.merge_events = read_events(run, "merge_events", "merge_keyframe_id", "merge_keyframe_timestamp");
    row.run.metrics_json = run.dump();
    auto it = truths.find(row.condition);
    if (it == truths.end())
      it = truths.emplace(row.condition, read_sequence_truth(out / "sequences" / row.condition)).first;
    row.places = judge_events(row.run, it->second.poses, it->second.camera, simulator_floor(), rule);
    rows.push_back(std::move(row));
  }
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
  md << std::setprecision(1) << s.fps << " | " << (s.frames_total ? 100.0 * s.frames_in_largest_map / s.frames_total : 0.0)
     << "% | ";
  const PlaceCounts c = count_places(row.places);
  auto pair = [&](int t, int f, int u) {
    md << t << " / " << f;
    if (u) md << " (" << u << " unjudged)";
    md << " |";
  };
  pair(c.loops_true, c.loops_false, c.loops_unjudged);
  md << ' ';
  pair(c.merges_true, c.merges_false, c.merges_unjudged);
  md << '\n';
  return md.str();
}

std::string markdown_table(const std::vector<Row>& rows) {
  std::string md =
      "| condition | mission | init (s) | tracked (of them posed after init) | keyframes | map points | ATE RMS (mm) "
      "| ATE / distance | scale drift | fps | in largest map | loops true / false | merges true / false |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) md += markdown_row(r);
  return md;
}

namespace {

// Conditions or missions in their first order in the rows.
std::vector<std::pair<std::string, PlaceCounts>> counts_by(const std::vector<Row>& rows, bool by_condition) {
  std::vector<std::pair<std::string, PlaceCounts>> out;
  for (const auto& r : rows) {
    const std::string& key = by_condition ? r.condition : r.mission;
    auto it = std::find_if(out.begin(), out.end(), [&](const auto& p) { return p.first == key; });
    if (it == out.end()) it = out.insert(out.end(), {key, PlaceCounts{}});
    it->second += count_places(r.places);
  }
  return out;
}

void counts_line(std::ostringstream& md, const std::string& name, const PlaceCounts& c) {
  md << "| " << name << " | " << c.loops_true << " | " << c.loops_false << " | " << c.merges_true << " | "
     << c.merges_false << " | " << c.loops_unjudged + c.merges_unjudged << " |\n";
}

std::string counts_json(const PlaceCounts& c) {
  return aie::host::JsonObject()
      .add("loops_true", c.loops_true)
      .add("loops_false", c.loops_false)
      .add("loops_unjudged", c.loops_unjudged)
      .add("merges_true", c.merges_true)
      .add("merges_false", c.merges_false)
      .add("merges_unjudged", c.merges_unjudged)
      .str();
}

std::string event_json(const JudgedEvent& e) {
  aie::host::JsonObject j;
  j.add("kind", e.kind)
      .add("verdict", verdict_name(e.verdict))
      .add("timestamp", e.event.timestamp)
      .add("keyframe_id", static_cast<unsigned long long>(e.event.keyframe_id))
      .add("match_keyframe_id", static_cast<unsigned long long>(e.event.match_keyframe_id))
      .add("match_timestamp", e.event.match_timestamp)  // null when unknown
      .add("match_timestamp_exact", e.event.match_timestamp_exact)
      .add("inliers", e.event.inliers)
      .add("matches", e.event.matches)
      .add("scale", e.event.scale);
  if (e.verdict == Verdict::unjudged)
    j.add("why", e.why);
  else
    j.add("centre_distance_m", e.place.centre_distance_m)
        .add("axis_angle_deg", e.place.axis_angle_deg)
        .add("shared_view", e.place.shared_view);
  return j.str();
}

}  // namespace

std::string markdown_places(const std::vector<Row>& rows) {
  std::ostringstream md;
  md << "| loops and merges | loops true | loops false | merges true | merges false | unjudged |\n"
        "|---|---|---|---|---|---|\n";
  PlaceCounts all;
  for (const auto& [cond, c] : counts_by(rows, true)) {
    counts_line(md, cond, c);
    all += c;
  }
  for (const auto& [mission, c] : counts_by(rows, false)) counts_line(md, "mission " + mission, c);
  counts_line(md, "all", all);
  bool first = true;
  for (const auto& r : rows)
    for (const auto& e : r.places) {
      if (e.verdict == Verdict::same_place) continue;
      md << (first ? "\n" : "") << "- " << (e.verdict == Verdict::false_place ? "FALSE " : "unjudged ") << e.kind << ": " << r.condition
         << ", " << r.mission << ", keyframe " << e.event.keyframe_id << " (t " << std::fixed << std::setprecision(2)
         << e.event.timestamp << " s) with " << e.event.match_keyframe_id << " (t " << e.event.match_timestamp
         << " s), " << e.event.inliers << " inliers";
      if (e.verdict == Verdict::false_place)
        md << ", true centres " << std::setprecision(3) << e.place.centre_distance_m << " m apart, axes "
           << std::setprecision(1) << e.place.axis_angle_deg << " deg, shared view " << std::setprecision(2)
           << e.place.shared_view;
      else
        md << ": " << e.why;
      md << "\n";
      first = false;
    }
  return md.str();
}

namespace {

// The results (with each run's metrics.json under "run" when with_runs) and
// the counts by condition, by mission and in all.
std::string results_json(const std::vector<Row>& rows, bool with_runs) {
  std::vector<std::string> records;
  PlaceCounts all;
  for (const auto& r : rows) {
    std::vector<std::string> events;
    for (const auto& e : r.places) events.push_back(event_json(e));
    const PlaceCounts c = count_places(r.places);
    all += c;
    aie::host::JsonObject record;
    record.add("condition", r.condition).add("mission", r.mission).raw("places", counts_json(c)).add("place_events", events);
    if (with_runs) record.raw("run", r.run.metrics_json);
    records.push_back(record.str());
  }
  aie::host::JsonObject by_condition, by_mission;
  for (const auto& [k, c] : counts_by(rows, true)) by_condition.raw(k, counts_json(c));
  for (const auto& [k, c] : counts_by(rows, false)) by_mission.raw(k, counts_json(c));
  return aie::host::JsonObject()
      .add("results", records)
      .raw("places_by_condition", by_condition.str())
      .raw("places_by_mission", by_mission.str())
      .raw("places", counts_json(all))
      .raw("same_place_rule",
           aie::host::JsonObject().add("min_shared_view", aie::eval::SamePlaceRule{}.min_shared_view).str())
      .str();
}

}  // namespace

std::string to_json(const std::vector<Row>& rows) { return results_json(rows, true); }
std::string places_json(const std::vector<Row>& rows) { return results_json(rows, false); }

}  // namespace aie::experiment
