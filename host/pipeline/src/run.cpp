#include "aie/pipeline/run.hpp"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <boost/filesystem.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/camera/orbslam_settings.hpp"
#include "aie/camera/pinhole_camera.hpp"
#include "aie/dataset/sequence.hpp"
#include "aie/eval/trajectory.hpp"
#include "aie/host/enhancement_chain.hpp"
#include "aie/host/json.hpp"
#include "aie/slam/system.hpp"

namespace fs = boost::filesystem;

namespace aie::pipeline {

double peak_rss_mb() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;  // Linux reports KiB
}

void write_ply(const std::string& path, const std::vector<std::array<double, 3>>& points) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot write");
  f << "ply\nformat ascii 1.0\ncomment aie map points (world frame of the largest map)\nelement vertex "
    << points.size() << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  f << std::setprecision(7);
  for (const auto& p : points) f << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
}

namespace {

using aie::host::JsonObject;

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

// The camera, in the order of precedence the user expects.
aie::camera::PinholeCamera pick_camera(const RunOptions& o, const aie::host::Mission& m,
                                       const aie::dataset::SequenceReader& seq, std::string& source) {
  if (!o.camera.empty()) {
    source = o.camera;
    return aie::camera::load_camera_yaml(source);
  }
  if (!m.camera_path().empty()) {
    source = m.camera_path();
    return aie::camera::load_camera_yaml(source);
  }
  if (seq.camera()) {
    source = seq.camera_path();
    return *seq.camera();
  }
  throw std::runtime_error("no camera: give --camera FILE, set camera in the mission, or put a camera.yaml in " +
                           o.dataset);
}

// ORB settings in the order of precedence: the mission's slam {} where it
// sets them, else the camera file's ORBextractor.* (an ORB-SLAM3 settings
// file configures the features as it did in ORB-SLAM3), else the core's
// defaults. Each mission value that overrides a different file value is
// said in `notes`.
void apply_orb_settings(const aie::v1::SlamSettings& s, const aie::camera::OrbExtractorSettings& file,
                        const std::string& file_path, aie::slam::Config& c, std::vector<std::string>& notes) {
  auto pick = [&](auto& target, const auto& from_file, auto mission_value, bool mission_set, const char* mission_key,
                  const char* file_key) {
    if (from_file) target = *from_file;
    if (!mission_set) return;
    if (from_file && *from_file != mission_value) {
      std::ostringstream note;
      note << "mission slam." << mission_key << " " << mission_value << " overrides " << file_key << " "
           << *from_file << " in " << file_path;
      notes.push_back(note.str());
    }
    target = mission_value;
  };
  pick(c.features, file.features, s.features(), s.features() != 0, "features", "ORBextractor.nFeatures");
  pick(c.levels, file.levels, s.pyramid_levels(), s.pyramid_levels() != 0, "pyramid_levels", "ORBextractor.nLevels");
  pick(c.scale_factor, file.scale_factor, s.scale_factor(), s.scale_factor() > 0, "scale_factor",
       "ORBextractor.scaleFactor");
  pick(c.ini_fast, file.ini_fast, s.ini_fast_threshold(), s.ini_fast_threshold() != 0, "ini_fast_threshold",
       "ORBextractor.iniThFAST");
  pick(c.min_fast, file.min_fast, s.min_fast_threshold(), s.min_fast_threshold() != 0, "min_fast_threshold",
       "ORBextractor.minThFAST");
  if (c.min_fast > c.ini_fast)
    throw std::runtime_error("ORB FAST thresholds: min " + std::to_string(c.min_fast) + " exceeds ini " +
                             std::to_string(c.ini_fast) + " once the mission (slam.*_fast_threshold) and " +
                             file_path + " (ORBextractor.*ThFAST) are combined");
}

aie::slam::Config slam_config(const aie::v1::SlamSettings& s, const RunOptions& o,
                              const aie::camera::OrbExtractorSettings& file_orb, const std::string& file_path,
                              std::vector<std::string>& notes) {
  aie::slam::Config c;
  apply_orb_settings(s, file_orb, file_path, c, notes);
  if (s.init_feature_factor()) c.init_feature_factor = s.init_feature_factor();
  if (s.init_min_parallax_deg() > 0) c.init_min_parallax_deg = s.init_min_parallax_deg();
  if (s.init_min_parallax_deg_enhanced() > 0) c.init_min_parallax_deg_enhanced = s.init_min_parallax_deg_enhanced();
  if (s.has_final_ba_iterations()) c.final_ba_iterations = s.final_ba_iterations();
  if (s.final_ba_max_keyframes()) c.final_ba_max_keyframes = s.final_ba_max_keyframes();
  if (s.has_init_all_levels_fallback()) c.init_all_levels_fallback = s.init_all_levels_fallback();
  if (s.has_coarse_start_parallax_power()) c.coarse_start_parallax_power = s.coarse_start_parallax_power();
  if (s.has_pose_frames_before_init()) c.pose_frames_before_init = s.pose_frames_before_init();
  c.deterministic = s.deterministic() || o.deterministic;
  c.seed = s.seed();
  c.threaded = o.threaded_mapping && !c.deterministic;
  c.wait_for_local_mapping = !s.live_camera();
  return c;
}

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

}  // namespace

RunSummary run(const RunOptions& o) {
  RunSummary sum;
  const auto mission = aie::host::load_mission(o.mission);
  aie::host::PluginRegistry::Options ro;
  ro.extra_dirs = o.plugin_paths;
  for (const auto& d : mission.plugin_dirs()) ro.extra_dirs.push_back(d);
  const auto registry = aie::host::PluginRegistry::discover(ro);
  aie::host::validate_mission(mission, registry);
  aie::host::EnhancementChain chain(mission, registry, aie::host::EnhancementChain::Options{o.strict_plugins});

  aie::dataset::OpenOptions dopts;
  dopts.fps = o.image_fps;
  dopts.skip_bad_frames = o.skip_bad_frames;
  auto seq = aie::dataset::open_sequence(o.dataset, dopts);
  std::string camera_source;
  const auto source_camera = pick_camera(o, mission, *seq, camera_source);
  // The settings file's other keys: Camera.newWidth/newHeight resize every
  // frame before the SLAM (after the enhancers, which see the images as
  // recorded), and ORBextractor.* configure the features.
  const auto settings = aie::camera::load_orbslam_settings(camera_source);
  const bool resize = settings.resizes(source_camera);
  const auto camera = settings.tracking_camera(source_camera);

  fs::create_directories(o.out_dir);
  const fs::path out(o.out_dir);
  if (o.save_enhanced) fs::create_directories(out / "enhanced");
  std::ofstream frames_csv((out / "frames.csv").string());
  if (!frames_csv) throw std::runtime_error((out / "frames.csv").string() + ": cannot write");
  frames_csv << "index,timestamp,label,chain,enhance_ms,slam_ms,features,inliers,state,keyframe,brightness,uism,"
                "contrast,confidence,error\n";

  std::vector<std::string> notes;
  const auto cfg = slam_config(mission.config.slam(), o, settings.orb, camera_source, notes);
  if (!o.quiet)
    for (const auto& note : notes) std::cerr << "aie run: " << note << '\n';
  aie::slam::System slam(camera, cfg);

  const auto t_start = std::chrono::steady_clock::now();
  aie::dataset::Frame frame;
  double first_ts = NAN, last_ts = NAN;
  int64_t n = 0;
  const int64_t expected = static_cast<int64_t>(seq->size());
  while ((o.max_frames < 0 || n < o.max_frames) && seq->next(frame)) {
    if (std::isnan(first_ts)) first_ts = frame.timestamp;
    last_ts = frame.timestamp;
    auto enh = chain.process(frame.image, frame.index, frame.timestamp);
    if (enh.failed) {
      ++sum.enhancement_failures;
      if (sum.enhancement_failures <= 5)
        std::cerr << "aie run: frame " << frame.index << " (" << frame.path << "): " << enh.error
                  << "; SLAM gets it unenhanced\n";
    }
    if (!enh.label.empty()) {
      ++sum.labels[enh.label];
      sum.frame_labels.emplace_back(frame.timestamp, enh.label);
    }
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat slam_image = enh.image;
    if (resize) {
      // Only frames of the calibrated size: resizing any other would hide a wrong camera file.
      if (enh.image.cols != source_camera.width || enh.image.rows != source_camera.height)
        throw std::runtime_error(frame.path + ": the frame is " + std::to_string(enh.image.cols) + "x" +
                                 std::to_string(enh.image.rows) + " but " + camera_source + " calibrates " +
                                 std::to_string(source_camera.width) + "x" + std::to_string(source_camera.height));
      cv::resize(enh.image, slam_image, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_LINEAR);
    }
    aie::slam::FrameInfo info;
    info.enhanced = !enh.failed && !enh.steps.empty();
    const auto tr = slam.track(slam_image, frame.timestamp, info);
    const double slam_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (o.save_enhanced) {
      std::ostringstream name;
      name << std::setw(6) << std::setfill('0') << frame.index << ".png";
      cv::imwrite((out / "enhanced" / name.str()).string(), enh.image);
    }
    frames_csv << frame.index << ',' << std::fixed << std::setprecision(6) << frame.timestamp << ','
               << csv_field(enh.label) << ',' << csv_field(enh.chain) << ',' << std::setprecision(3) << enh.total_ms
               << ',' << slam_ms << ',' << tr.features << ',' << tr.inliers << ',' << aie::slam::to_string(tr.state)
               << ',' << (tr.new_keyframe ? 1 : 0) << ',' << measurements_csv(enh) << ',' << csv_field(enh.error)
               << '\n';
    ++n;
    if (o.progress && !o.quiet && (n % 5 == 0 || n == expected)) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      const double fps = n / std::max(s, 1e-9);
      std::cerr << "\rframe " << n;
      if (expected > 0) std::cerr << "/" << expected;
      std::cerr << "  " << std::setprecision(1) << std::fixed << fps << " fps  " << aie::slam::to_string(tr.state)
                << "  " << (enh.label.empty() ? enh.chain : enh.label + " -> " + enh.chain);
      if (expected > 0) std::cerr << "  ETA " << static_cast<int>((expected - n) / std::max(fps, 1e-9)) << " s";
      std::cerr << "        " << std::flush;
    }
  }
  if (o.progress && !o.quiet) std::cerr << '\n';
  // fps counts the frame loop only: the final BA after it is reported apart.
  const double loop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (o.progress && !o.quiet && cfg.final_ba_iterations > 0) std::cerr << "final BA over the whole map...\n";
  slam.shutdown();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  const auto stats = slam.stats();
  if (stats.final_ba_skipped_maps > 0 && !o.quiet)
    std::cerr << "final BA skipped for " << stats.final_ba_skipped_maps << " map(s) with more than "
              << cfg.final_ba_max_keyframes << " keyframes (slam.final_ba_max_keyframes)\n";
  const auto traj = slam.trajectory();
  const auto kf_traj = slam.keyframe_trajectory();
  aie::eval::write_tum(to_trajectory(traj), (out / "trajectory.txt").string());
  aie::eval::write_tum(to_trajectory(kf_traj), (out / "keyframes.txt").string());

  // Poses of different maps have different frames and scales: evaluate the
  // map that tracked the most frames, and write each map's own file.
  std::map<uint64_t, int> per_map;
  for (const auto& p : traj) ++per_map[p.map_id];
  int64_t main_map = -1;
  int best = 0;
  for (const auto& [id, count] : per_map)
    if (count > best) best = count, main_map = static_cast<int64_t>(id);
  sum.frames_in_largest_map = best;
  if (per_map.size() > 1)
    for (const auto& [id, count] : per_map)
      aie::eval::write_tum(to_trajectory(traj, static_cast<int64_t>(id)),
                           (out / ("trajectory_map" + std::to_string(id) + ".txt")).string());
  std::vector<std::array<double, 3>> pts;
  for (const auto& p : slam.map_points()) pts.push_back({p.x(), p.y(), p.z()});
  write_ply((out / "map.ply").string(), pts);

  sum.frames_total = static_cast<int>(n);
  sum.frames_tracked = stats.frames_tracked;
  sum.frames_posed_after_init = stats.frames_posed_after_init;
  sum.frames_skipped = static_cast<int>(seq->issues().size());
  sum.init_time_s = stats.init_time_s;
  sum.tracking_duration_s = stats.tracking_duration_s;
  sum.keyframes = stats.keyframes;
  sum.map_points = stats.map_points;
  sum.maps = stats.maps;
  sum.fps = n / std::max(loop_s, 1e-9);
  sum.peak_rss_mb = peak_rss_mb();
  sum.waits_for_local_mapping = cfg.threaded && cfg.wait_for_local_mapping;
  sum.mapping_wait_s = stats.mapping_wait_s;

  JsonObject m;
  m.add("mission", mission.config.name())
      .add("dataset", o.dataset)
      .add("camera", camera_source)
      .raw("slam_image_size", "[" + std::to_string(camera.width) + ", " + std::to_string(camera.height) + "]")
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
      .add("sequence_duration_s", std::isnan(first_ts) ? 0.0 : last_ts - first_ts)
      .add("keyframes", sum.keyframes)
      .add("map_points", sum.map_points)
      .add("maps", sum.maps)
      .add("fps", sum.fps)
      .add("wall_s", wall_s)
      .add("peak_rss_mb", sum.peak_rss_mb)
      .add("deterministic", cfg.deterministic)
      .add("threaded_mapping", cfg.threaded)
      .add("waits_for_local_mapping", sum.waits_for_local_mapping)
      .add("local_ba_cut_short", stats.local_ba_aborted)
      .add("final_ba_iterations", cfg.final_ba_iterations)
      .add("final_ba_skipped_maps", stats.final_ba_skipped_maps);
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

  if (!seq->groundtruth_path().empty()) {
    // A broken ground-truth file must not cost the run its outputs: the
    // trajectory and map are written; the metrics say why there is no ATE.
    try {
      const auto gt = seq->groundtruth();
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
  sum.metrics_json = m.str();
  std::ofstream((out / "metrics.json").string()) << sum.metrics_json << '\n';
  return sum;
}

}  // namespace aie::pipeline
