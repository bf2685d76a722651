// Opening a run: the mission and its plugins, the dataset, the camera and the
// ORB-SLAM3 settings file's other keys, the SLAM, the output folder.
#include <iostream>
#include <sstream>

#include <boost/filesystem.hpp>

#include "aie/camera/orbslam_settings.hpp"
#include "run_parts.hpp"

namespace fs = boost::filesystem;

namespace aie::pipeline {

namespace {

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

}  // namespace

std::unique_ptr<OpenedRun> open_run(const RunOptions& o) {
  auto run = std::make_unique<OpenedRun>();
  run->mission = aie::host::load_mission(o.mission);
  aie::host::PluginRegistry::Options ro;
  ro.extra_dirs = o.plugin_paths;
  for (const auto& d : run->mission.plugin_dirs()) ro.extra_dirs.push_back(d);
  run->registry = std::make_unique<aie::host::PluginRegistry>(aie::host::PluginRegistry::discover(ro));
  aie::host::validate_mission(run->mission, *run->registry);
  run->chain = std::make_unique<aie::host::EnhancementChain>(run->mission, *run->registry,
                                                             aie::host::EnhancementChain::Options{o.strict_plugins});

  aie::dataset::OpenOptions dopts;
  dopts.fps = o.image_fps;
  dopts.skip_bad_frames = o.skip_bad_frames;
  run->sequence = aie::dataset::open_sequence(o.dataset, dopts);
  run->source_camera = pick_camera(o, run->mission, *run->sequence, run->camera_source);
  // The settings file's other keys: Camera.newWidth/newHeight resize every
  // frame before the SLAM (after the enhancers, which see the images as
  // recorded), and ORBextractor.* configure the features.
  const auto settings = aie::camera::load_orbslam_settings(run->camera_source);
  run->resize = settings.resizes(run->source_camera);
  run->camera = settings.tracking_camera(run->source_camera);

  fs::create_directories(o.out_dir);
  run->out = fs::path(o.out_dir);
  if (o.save_enhanced) fs::create_directories(run->out / "enhanced");
  run->frames_csv = std::make_unique<FramesCsv>((run->out / "frames.csv").string());

  std::vector<std::string> notes;
  run->slam_config = slam_config(run->mission.config.slam(), o, settings.orb, run->camera_source, notes);
  if (!o.quiet)
    for (const auto& note : notes) std::cerr << "aie run: " << note << '\n';
  run->slam = std::make_unique<aie::slam::System>(run->camera, run->slam_config);
  return run;
}

}  // namespace aie::pipeline
