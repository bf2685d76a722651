// What a run writes: frames.csv as it goes, the trajectories checkpointed as
// it goes; once the frames are done or the run stopped, the trajectories, the
// map, metrics.json (how the run ended) and the error against the ground truth.
#include <sys/resource.h>

#include <cmath>
#include <iomanip>
#include <iterator>
#include <map>
#include <iostream>
#include <sstream>

#include "aie/eval/trajectory.hpp"
#include "aie/host/json.hpp"
#include "aie/slam/io/map_file.hpp"
#include "run_parts.hpp"

namespace aie::pipeline {

using aie::host::JsonObject;

double peak_rss_mb() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;  // Linux reports KiB
}

void write_ply(const std::string& path, const std::vector<std::array<double, 3>>& points) {
  std::ostringstream f;
  f << "ply\nformat ascii 1.0\ncomment aie map points (world frame of the largest map)\nelement vertex "
    << points.size() << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  f << std::setprecision(7);
  for (const auto& p : points) f << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  write_file_atomically(path, f.str());
}

namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// frames.csv's brightness, uism, contrast and confidence (the classifier's probability
// of its label): what the fusion plugin decided from; empty cells without a
// classifier.
std::string measurements_csv(const aie::host::FrameEnhancement& enh) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(4);
  const auto& m = enh.assessment.metrics();
  if (m.has_brightness()) o << m.brightness();
  o << ',';
  if (m.has_uism()) o << m.uism();
  o << ',';
  if (m.has_contrast()) o << m.contrast();
  o << ',';
  for (const auto& p : enh.classification.probabilities())
    if (p.label() == enh.label) o << p.probability();
  return o.str();
}

// frames.csv's last columns, the luma's noise sigma (grey levels) and its
// median 32x32 block contrast, empty without a classifier: appended, so
// readers of the earlier columns keep working.
std::string appended_measurements_csv(const aie::host::FrameEnhancement& enh) {
  std::ostringstream o;
  const auto& m = enh.assessment.metrics();
  o << std::fixed << std::setprecision(4);
  if (m.has_noise()) o << m.noise();
  o << ',';
  if (m.has_block_contrast()) o << m.block_contrast();
  return o.str();
}

aie::eval::Trajectory to_trajectory(const std::vector<aie::slam::StampedPose>& poses, int64_t only_map = -1) {
  aie::eval::Trajectory t;
  for (const auto& p : poses) {
    if (only_map >= 0 && static_cast<int64_t>(p.map_id) != only_map) continue;
    aie::eval::StampedPose s;
    s.timestamp = p.timestamp;
    s.t = p.T_world_cam.translation();
    s.q = Eigen::Quaterniond(p.T_world_cam.rotation());
    t.poses.push_back(s);
  }
  return t;
}

double path_length(const aie::eval::Trajectory& t) {
  double d = 0;
  for (size_t i = 1; i < t.poses.size(); ++i) d += (t.poses[i].t - t.poses[i - 1].t).norm();
  return d;
}

struct LargestMap {
  int64_t id = -1;  // -1: no pose
  int frames = 0;
};

// Poses of different maps have different frames and scales: the map that
// tracked the most frames is the one evaluated.
LargestMap largest_map(const std::vector<aie::slam::StampedPose>& traj) {
  std::map<uint64_t, int> per_map;
  for (const auto& p : traj) ++per_map[p.map_id];
  LargestMap largest;
  for (const auto& [id, count] : per_map)
    if (count > largest.frames) largest.frames = count, largest.id = static_cast<int64_t>(id);
  return largest;
}

void write_tum_file(const aie::eval::Trajectory& t, const boost::filesystem::path& path) {
  std::ostringstream text;
  aie::eval::write_tum(t, text);
  write_file_atomically(path.string(), text.str());
}

// trajectory.txt, keyframes.txt, and each map its own file when there are
// several; the names of the files written go to `written`.
void write_trajectory_files(const boost::filesystem::path& out, const std::vector<aie::slam::StampedPose>& traj,
                            const std::vector<aie::slam::StampedPose>& kf_traj, std::vector<std::string>* written) {
  write_tum_file(to_trajectory(traj), out / "trajectory.txt");
  if (written) written->push_back("trajectory.txt");
  write_tum_file(to_trajectory(kf_traj), out / "keyframes.txt");
  if (written) written->push_back("keyframes.txt");
  std::map<uint64_t, int> per_map;
  for (const auto& p : traj) ++per_map[p.map_id];
  if (per_map.size() > 1)
    for (const auto& [id, count] : per_map) {
      const std::string name = "trajectory_map" + std::to_string(id) + ".txt";
      write_tum_file(to_trajectory(traj, static_cast<int64_t>(id)), out / name);
      if (written) written->push_back(name);
    }
}

// What metrics.json and aie run's exit code say: the reason the loop stopped
// early, else whether what it made can be used. A failed write outranks both:
// the files a script would read are not all there.
void decide_status(const OpenedRun& run, const FrameLoopResult& loop, const std::string& output_error,
                   RunSummary& sum) {
  sum.completed = loop.completed;
  sum.stop_reason = loop.stop_reason;
  if (!output_error.empty()) {
    sum.status = ExitStatus::output_error;
    sum.error = loop.completed ? output_error : loop.error + "; then " + output_error;
  } else if (!loop.completed) {
    sum.status = loop.stop_status;
    sum.error = loop.error;
  } else if (loop.frames == 0) {
    sum.status = ExitStatus::bad_input;
    sum.error = run.sequence->path() + ": no frame could be read";
    const auto& issues = run.sequence->issues();
    if (!issues.empty())
      sum.error += " (" + std::to_string(issues.size()) + " skipped; the first, frame " +
                   std::to_string(issues.front().index) + ", " + issues.front().path + ": " + issues.front().reason + ")";
  } else if (sum.enhancement_failures > 0 && sum.enhancement_failures == loop.enhancement_attempts) {
    sum.status = ExitStatus::plugin_failure;
    sum.error = "every enhancement failed (" + std::to_string(sum.enhancement_failures) + " of " +
                std::to_string(loop.frames) + " frames went to the SLAM unenhanced)";
  } else if (sum.init_time_s < 0 && sum.localised_after_s < 0) {
    sum.status = ExitStatus::never_initialised;
    sum.error = sum.keyframes_loaded > 0
                    ? "the SLAM never relocalised in the loaded map nor initialised a new one"
                    : "the SLAM never initialised (init_failures in metrics.json says why)";
  } else {
    sum.status = ExitStatus::ok;
    sum.error.clear();
  }
}

void fill_summary(const aie::slam::Stats& stats, const aie::slam::Config& cfg, const OpenedRun& run,
                  const FrameLoopResult& loop, RunSummary& sum) {
  sum.frames_total = static_cast<int>(loop.frames);
  sum.frames_tracked = stats.frames_tracked;
  sum.frames_posed_after_init = stats.frames_posed_after_init;
  sum.frames_skipped = static_cast<int>(run.sequence->issues().size());
  sum.init_time_s = stats.init_time_s;
  sum.tracking_duration_s = stats.tracking_duration_s;
  sum.keyframes = stats.keyframes;
  sum.map_points = stats.map_points;
  sum.maps = stats.maps;
  sum.fps = loop.frames / std::max(loop.loop_s, 1e-9);
  sum.peak_rss_mb = peak_rss_mb();
  sum.waits_for_local_mapping = cfg.threaded && cfg.wait_for_local_mapping;
  sum.mapping_wait_s = stats.mapping_wait_s;
  sum.keyframes_loaded = stats.keyframes_loaded;
  // A run in a loaded map starts lost: its first relocalisation is its start.
  if (stats.keyframes_loaded > 0 && !stats.relocalisations.empty() && !std::isnan(loop.first_timestamp))
    sum.localised_after_s = stats.relocalisations.front().timestamp - loop.first_timestamp;
}

// The loops' and merges' keyframes with their timestamps. The matched
// keyframe is an old one that the event does not report the time of: the
// final atlas has it, unless culling removed it since; then its nearest live
// keyframe by id stands in (ids are handed out in frame order).
void fill_place_events(const aie::slam::Stats& stats, const aie::slam::System* slam, RunSummary& sum) {
  sum.loop_events.clear();
  sum.merge_events.clear();
  if (stats.loops.empty() && stats.merges.empty()) return;
  std::map<uint64_t, double> kf_time;
  if (slam) {
    try {
      for (const auto& m : slam->export_atlas().maps)
        for (const auto& k : m.keyframes) kf_time[k.id] = k.timestamp;
    } catch (const std::exception& e) {
      std::cerr << "aie run: the keyframes of the loops cannot be read: " << e.what() << '\n';
    }
  }
  auto event = [&](double timestamp, uint64_t keyframe_id, uint64_t match_keyframe_id, int inliers, int matches,
                   double scale) {
    PlaceEvent e;
    e.timestamp = timestamp;
    e.keyframe_id = keyframe_id;
    e.match_keyframe_id = match_keyframe_id;
    e.inliers = inliers;
    e.matches = matches;
    e.scale = scale;
    e.match_timestamp = std::nan("");
    e.match_timestamp_exact = false;
    if (kf_time.empty()) return e;
    auto it = kf_time.lower_bound(e.match_keyframe_id);
    if (it != kf_time.end() && it->first == e.match_keyframe_id) {
      e.match_timestamp = it->second;
      e.match_timestamp_exact = true;
      return e;
    }
    if (it == kf_time.end() || (it != kf_time.begin() && e.match_keyframe_id - std::prev(it)->first <= it->first - e.match_keyframe_id))
      --it;
    e.match_timestamp = it->second;
    return e;
  };
  for (const auto& l : stats.loops)
    sum.loop_events.push_back(event(l.timestamp, l.keyframe_id, l.loop_keyframe_id, l.inliers, l.matches, l.scale));
  for (const auto& g : stats.merges)
    sum.merge_events.push_back(event(g.timestamp, g.keyframe_id, g.merge_keyframe_id, g.inliers, g.matches, g.scale));
}

void add_match_time(JsonObject& e, const char* key, const PlaceEvent& p) {
  if (std::isnan(p.match_timestamp))
    e.raw(key, "null");
  else
    e.add(key, p.match_timestamp);
  e.add(std::string(key) + "_exact", p.match_timestamp_exact);
}

// metrics.json up to the ground truth's figures.
JsonObject run_metrics(const OpenedRun& run, const RunOptions& o, const FrameLoopResult& loop,
                       const aie::slam::Stats& stats, const RunSummary& sum) {
  const auto& cfg = run.slam_config;
  const int64_t n = loop.frames;
  JsonObject m;
  m.add("mission", run.mission.config.name())
      .add("dataset", o.dataset)
      .add("camera", run.camera_source)
      .raw("slam_image_size", "[" + std::to_string(run.camera.width) + ", " + std::to_string(run.camera.height) + "]")
      .add("frames_total", sum.frames_total)
      .add("frames_tracked", sum.frames_tracked)
      .add("frames_posed_after_init", sum.frames_posed_after_init)
      .add("frames_skipped", sum.frames_skipped)
      .add("tracked_fraction", n ? static_cast<double>(sum.frames_tracked) / n : 0.0)
      .add("frames_in_largest_map", sum.frames_in_largest_map)
      .add("largest_map_fraction", n ? static_cast<double>(sum.frames_in_largest_map) / n : 0.0)
      .add("enhancement_failures", sum.enhancement_failures)
      .add("initialized", stats.init_time_s >= 0);
  if (stats.init_time_s >= 0)
    m.add("init_time_s", stats.init_time_s).add("init_min_parallax_deg", stats.init_min_parallax_deg);
  else
    m.raw("init_time_s", "null");
  m.add("tracking_duration_s", sum.tracking_duration_s)
      .add("sequence_duration_s", std::isnan(loop.first_timestamp) ? 0.0 : loop.last_timestamp - loop.first_timestamp)
      .add("keyframes", sum.keyframes)
      .add("map_points", sum.map_points)
      .add("maps", sum.maps)
      .add("fps", sum.fps)
      .add("wall_s", loop.wall_s)
      .add("peak_rss_mb", sum.peak_rss_mb)
      .add("deterministic", cfg.deterministic)
      .add("threaded_mapping", cfg.threaded)
      .add("waits_for_local_mapping", sum.waits_for_local_mapping)
      .add("local_ba_cut_short", stats.local_ba_aborted)
      .add("final_ba_iterations", cfg.final_ba_iterations)
      .add("final_ba_skipped_maps", stats.final_ba_skipped_maps);
  // Returns from a loss without a new map (docs/design/0016-relocalisation.md).
  std::vector<std::string> returns;
  for (const auto& r : stats.relocalisations) {
    JsonObject e;
    e.add("timestamp", r.timestamp)
        .add("frames_lost", r.frames_lost)
        .add("seconds_lost", r.seconds_lost)
        .add("map_id", static_cast<unsigned long long>(r.map_id))
        .add("other_map", r.other_map);
    returns.push_back(e.str());
  }
  m.add("relocalisations", static_cast<unsigned long>(stats.relocalisations.size()))
      .add("relocalisation_events", returns)
      .add("relocalisation_attempts", stats.relocalisation_attempts)
      .add("keyframes_indexed", stats.keyframes_indexed);
  // Maps left as collapsing (docs/design/0019-map-collapse.md).
  std::vector<std::string> collapses;
  for (const auto& c : stats.collapses) {
    JsonObject e;
    e.add("timestamp", c.timestamp)
        .add("reason", c.reason)
        .add("map_id", static_cast<unsigned long long>(c.map_id))
        .add("depth_ratio", c.depth_ratio);
    collapses.push_back(e.str());
  }
  m.add("detect_map_collapse", cfg.detect_map_collapse)
      .add("collapses", static_cast<unsigned long>(stats.collapses.size()))
      .add("collapse_events", collapses);
  // Loops closed in a map (docs/design/0018-loop-closing.md).
  std::vector<std::string> loops;
  for (size_t i = 0; i < stats.loops.size(); ++i) {
    const auto& l = stats.loops[i];
    JsonObject e;
    e.add("timestamp", l.timestamp)
        .add("keyframe_id", static_cast<unsigned long long>(l.keyframe_id))
        .add("loop_keyframe_id", static_cast<unsigned long long>(l.loop_keyframe_id))
        .add("map_id", static_cast<unsigned long long>(l.map_id))
        .add("inliers", l.inliers)
        .add("matches", l.matches)
        .add("scale", l.scale);
    if (i < sum.loop_events.size()) add_match_time(e, "loop_keyframe_timestamp", sum.loop_events[i]);
    loops.push_back(e.str());
  }
  m.add("loop_closing", cfg.loop_closing)
      .add("loops_closed", static_cast<unsigned long>(stats.loops.size()))
      .add("loop_events", loops)
      .add("loops_refused", stats.loops_refused)
      .add("loop_closing_s", stats.loop_closing_s);
  // The global BAs after the loops, in the background while tracking went on.
  std::vector<std::string> global_bas;
  int global_bas_aborted = 0;
  double global_ba_s = 0;
  for (const auto& g : stats.global_bas) {
    JsonObject e;
    e.add("timestamp", g.timestamp)
        .add("map_id", static_cast<unsigned long long>(g.map_id))
        .add("keyframes", g.keyframes)
        .add("aborted", g.aborted)
        .add("seconds", g.seconds)
        .add("keyframes_propagated", g.keyframes_propagated)
        .add("points_propagated", g.points_propagated)
        .add("frames_during", g.frames_during);
    global_bas.push_back(e.str());
    global_bas_aborted += g.aborted ? 1 : 0;
    global_ba_s += g.seconds;
  }
  m.add("loop_global_ba", cfg.loop_global_ba)
      .add("global_bas", static_cast<unsigned long>(stats.global_bas.size()))
      .add("global_bas_aborted", global_bas_aborted)
      .add("global_ba_s", global_ba_s)
      .add("global_ba_events", global_bas);
  // Maps merged into the active one (docs/design/0021-map-merging.md).
  std::vector<std::string> merges;
  for (size_t i = 0; i < stats.merges.size(); ++i) {
    const auto& g = stats.merges[i];
    JsonObject e;
    e.add("timestamp", g.timestamp)
        .add("keyframe_id", static_cast<unsigned long long>(g.keyframe_id))
        .add("merge_keyframe_id", static_cast<unsigned long long>(g.merge_keyframe_id))
        .add("map_id", static_cast<unsigned long long>(g.map_id))
        .add("merged_map_id", static_cast<unsigned long long>(g.merged_map_id))
        .add("inliers", g.inliers)
        .add("matches", g.matches)
        .add("scale", g.scale)
        .add("keyframes_moved", g.keyframes_moved)
        .add("points_fused", g.points_fused);
    if (i < sum.merge_events.size()) add_match_time(e, "merge_keyframe_timestamp", sum.merge_events[i]);
    merges.push_back(e.str());
  }
  m.add("map_merging", cfg.map_merging && cfg.loop_closing)
      .add("merges", static_cast<unsigned long>(stats.merges.size()))
      .add("merge_events", merges)
      .add("merges_refused", stats.merges_refused);
  // Map files (slam/io/README.md).
  m.add("load_map", o.load_map).add("save_map", o.save_map).add("localisation_only", cfg.localisation_only);
  m.add("keyframes_loaded", sum.keyframes_loaded);
  if (sum.localised_after_s >= 0)
    m.add("localised_after_s", sum.localised_after_s);
  else
    m.raw("localised_after_s", "null");
  JsonObject orb;
  orb.add("features", cfg.features)
      .add("levels", cfg.levels)
      .add("scale_factor", cfg.scale_factor)
      .add("ini_fast", cfg.ini_fast)
      .add("min_fast", cfg.min_fast);
  m.add("orb", orb);
  // Where the SLAM's time went: total wall ms per step (track_wait_for_mapping:
  // tracking waiting for local mapping).
  JsonObject steps;
  for (const auto& [step, total] : stats.step_times_ms) steps.add(step, total.first);
  m.add("slam_step_ms", steps);
  JsonObject failures;
  for (const auto& [reason, count] : stats.init_failures) failures.add(reason, count);
  m.add("init_failures", failures);
  m.add("init_all_level_attempts", stats.init_all_level_attempts);
  JsonObject labels;
  for (const auto& [label, count] : sum.labels) labels.add(label, count);
  m.add("labels", labels);
  m.add("plugins_isolated", sum.plugins_isolated);
  JsonObject contained;
  for (const auto& [plugin, count] : sum.contained_plugin_failures) contained.add(plugin, static_cast<long long>(count));
  m.add("plugin_failures", contained);
  return m;
}

// The largest map against the ground truth: ATE, the windowed error and the
// error of the two-view start, into summary and metrics.json. A broken
// ground-truth file must not cost the run its outputs: the trajectory and map
// are written; the metrics say why there is no ATE.
void evaluate_against_ground_truth(const aie::dataset::SequenceReader& seq,
                                   const std::vector<aie::slam::StampedPose>& traj,
                                   const std::vector<aie::slam::StampedPose>& kf_traj, int64_t main_map,
                                   RunSummary& sum, JsonObject& m) {
  try {
    const auto gt = seq.groundtruth();
    sum.distance_travelled_m = path_length(gt);
    m.add("distance_travelled_m", sum.distance_travelled_m);
    const auto est = to_trajectory(traj, main_map);
    aie::eval::EvalOptions eo;
    eo.align = aie::eval::Alignment::sim3;
    sum.ate = aie::eval::evaluate(est, gt, eo);
    sum.has_ate = true;
    m.add("ate_rms", sum.ate.ate.rms)
        .add("ate_mean", sum.ate.ate.mean)
        .add("ate_median", sum.ate.ate.median)
        .add("ate_max", sum.ate.ate.max)
        .add("ate_rms_percent_of_distance",
             sum.distance_travelled_m > 0 ? 100.0 * sum.ate.ate.rms / sum.distance_travelled_m : 0.0)
        .add("ate_matched", static_cast<unsigned long>(sum.ate.matched))
        .add("ate_coverage", sum.ate.coverage)
        .add("scale_drift", sum.ate.scale_drift)  // null when NaN
        .add("ate_map", static_cast<long long>(main_map));
    sum.window_ate = aie::eval::windowed_ate(est, gt, kErrorWindowS, eo);
    JsonObject w;
    w.add("window_s", kErrorWindowS).add("windows", static_cast<unsigned long>(sum.window_ate.rms.size()));
    if (sum.window_ate.rms.empty())
      w.raw("rms_median", "null").raw("rms_max", "null");
    else
      w.add("rms_median", sum.window_ate.stats.median).add("rms_max", sum.window_ate.stats.max);
    m.add("window_ate", w);
    // A wrong or imprecise two-view start bends all that follows: say how
    // far it was from the truth.
    const auto kfs = to_trajectory(kf_traj, main_map);
    if (kfs.size() >= 2) {
      try {
        sum.init_error = aie::eval::relative_motion_error(kfs, gt, kfs.poses[0].timestamp, kfs.poses[1].timestamp);
        sum.has_init_error = true;
        m.add("init_rotation_error_deg", sum.init_error.rotation_deg)
            .add("init_direction_error_deg", sum.init_error.direction_deg);
      } catch (const std::invalid_argument& e) {
        // The ground truth does not cover the first keyframes: no figure, and why.
        m.raw("init_rotation_error_deg", "null")
            .raw("init_direction_error_deg", "null")
            .add("init_error_reason", e.what());
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "aie run: no ATE: " << e.what() << '\n';
    m.raw("ate_rms", "null").add("ate_error", e.what());
  }
}

}  // namespace

FramesCsv::FramesCsv(const std::string& path) : file_(path) {
  file_.append("index,timestamp,label,chain,enhance_ms,slam_ms,features,inliers,state,keyframe,brightness,uism,"
               "contrast,confidence,error,map,relocalized,collapse,noise,block_contrast\n");
}

void FramesCsv::write(const aie::dataset::Frame& frame, const aie::host::FrameEnhancement& enh, double slam_ms,
                      const aie::slam::TrackResult& tr) {
  std::ostringstream row;
  row << frame.index << ',' << std::fixed << std::setprecision(6) << frame.timestamp << ',' << csv_field(enh.label)
        << ',' << csv_field(enh.chain) << ',' << std::setprecision(3) << enh.total_ms << ',' << slam_ms << ','
        << tr.features << ',' << tr.inliers << ',' << aie::slam::to_string(tr.state) << ','
        << (tr.new_keyframe ? 1 : 0) << ',' << measurements_csv(enh) << ',' << csv_field(enh.error) << ','
      << (tr.has_pose ? tr.map_id : -1) << ',' << (tr.relocalized ? 1 : 0) << ','
      << (tr.map_collapsed ? 1 : 0) << ',' << appended_measurements_csv(enh) << '\n';
  file_.append(row.str());
}

void write_trajectories(const OpenedRun& run) {
  write_trajectory_files(run.out, run.slam->trajectory(), run.slam->keyframe_trajectory(), nullptr);
}

void write_outputs(OpenedRun& run, const FrameLoopResult& loop, const RunOptions& o, RunSummary& sum) {
  const auto& cfg = run.slam_config;
  std::string output_error;  // the first write that failed
  auto attempt = [&](const auto& write) {
    try {
      write();
    } catch (const std::exception& e) {
      std::cerr << "aie run: " << e.what() << '\n';
      if (output_error.empty()) output_error = e.what();
    }
  };
  // After an exception in the SLAM its state may not be readable: what can
  // be read is written, the rest is said.
  aie::slam::Stats stats;
  std::vector<aie::slam::StampedPose> traj, kf_traj;
  std::vector<std::array<double, 3>> pts;
  bool slam_readable = true;  // else the last checkpoint is kept rather than overwritten by nothing
  try {
    stats = run.slam->stats();
    traj = run.slam->trajectory();
    kf_traj = run.slam->keyframe_trajectory();
    for (const auto& p : run.slam->map_points()) pts.push_back({p.x(), p.y(), p.z()});
  } catch (const std::exception& e) {
    slam_readable = false;
    std::cerr << "aie run: the SLAM's results cannot be read: " << e.what() << '\n';
  }
  if (stats.final_ba_skipped_maps > 0 && !o.quiet)
    std::cerr << "final BA skipped for " << stats.final_ba_skipped_maps << " map(s) with more than "
              << cfg.final_ba_max_keyframes << " keyframes (slam.final_ba_max_keyframes)\n";
  const LargestMap largest = largest_map(traj);
  sum.frames_in_largest_map = largest.frames;
  if (run.outputs.trajectory && slam_readable)
    attempt([&] { write_trajectory_files(run.out, traj, kf_traj, &sum.files_written); });
  if (run.outputs.map && slam_readable)
    attempt([&] {
      write_ply((run.out / "map.ply").string(), pts);
      sum.files_written.push_back("map.ply");
    });
  if (!o.save_map.empty() && slam_readable)
    attempt([&] {
      write_file_atomically(o.save_map, aie::slam::io::encode_atlas(run.slam->export_atlas()));
      sum.files_written.push_back(o.save_map);
    });
  if (run.frames_csv)
    attempt([&] {
      run.frames_csv->close();
      sum.files_written.push_back("frames.csv");
    });

  fill_summary(stats, cfg, run, loop, sum);
  fill_place_events(stats, slam_readable ? run.slam.get() : nullptr, sum);
  JsonObject m = run_metrics(run, o, loop, stats, sum);
  if (!run.sequence->groundtruth_path().empty())
    evaluate_against_ground_truth(*run.sequence, traj, kf_traj, largest.id, sum, m);
  decide_status(run, loop, output_error, sum);
  m.add("completed", sum.completed)
      .add("stop_reason", sum.stop_reason)
      .add("exit_code", exit_code(sum.status))
      .add("exit_status", exit_status_name(sum.status));
  if (!sum.error.empty()) m.add("error", sum.error);
  sum.metrics_json = m.str();
  try {
    write_file_atomically((run.out / "metrics.json").string(), sum.metrics_json + "\n");
    sum.files_written.push_back("metrics.json");
  } catch (const std::exception& e) {
    std::cerr << "aie run: " << e.what() << '\n';
    decide_status(run, loop, output_error.empty() ? std::string(e.what()) : output_error, sum);
  }
}

}  // namespace aie::pipeline
