// Opening a run: the mission and its plugins, the dataset, the camera and the
// ORB-SLAM3 settings file's other keys, the SLAM, the output folder.
#include <iostream>
#include <sstream>

#include <boost/filesystem.hpp>

#include "aie/camera/orbslam_settings.hpp"
#include "aie/slam/io/map_file.hpp"
#include "aie/slam_settings/slam_settings.hpp"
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

// Each ORB value of the mission's slam {} that overrides a different one of
// the camera file's ORBextractor.*, as a note for the user.
std::vector<std::string> orb_override_notes(const aie::v1::SlamSettings& s,
                                            const aie::camera::OrbExtractorSettings& file,
                                            const std::string& file_path) {
  std::vector<std::string> notes;
  auto note = [&](const auto& from_file, bool mission_set, auto mission_value, const char* mission_key,
                  const char* file_key) {
    if (!mission_set || !from_file || *from_file == mission_value) return;
    std::ostringstream o;
    o << "mission slam." << mission_key << " " << mission_value << " overrides " << file_key << " " << *from_file
      << " in " << file_path;
    notes.push_back(o.str());
  };
  note(file.features, s.has_features(), s.features(), "features", "ORBextractor.nFeatures");
  note(file.levels, s.has_pyramid_levels(), s.pyramid_levels(), "pyramid_levels", "ORBextractor.nLevels");
  note(file.scale_factor, s.has_scale_factor(), s.scale_factor(), "scale_factor", "ORBextractor.scaleFactor");
  note(file.ini_fast, s.has_ini_fast_threshold(), s.ini_fast_threshold(), "ini_fast_threshold",
       "ORBextractor.iniThFAST");
  note(file.min_fast, s.has_min_fast_threshold(), s.min_fast_threshold(), "min_fast_threshold",
       "ORBextractor.minThFAST");
  return notes;
}

// The SLAM's settings in the order of precedence: the core's defaults, the
// camera file's ORBextractor.* (an ORB-SLAM3 settings file configures the
// features as it did in ORB-SLAM3), the mission's slam {}, and the command
// line's --deterministic and --sync-mapping.
aie::slam::Config slam_config(const aie::v1::SlamSettings& s, const RunOptions& o,
                              const aie::camera::OrbExtractorSettings& file_orb, const std::string& file_path) {
  aie::slam::Config c;
  if (file_orb.features) c.features = *file_orb.features;
  if (file_orb.levels) c.levels = *file_orb.levels;
  if (file_orb.scale_factor) c.scale_factor = *file_orb.scale_factor;
  if (file_orb.ini_fast) c.ini_fast = *file_orb.ini_fast;
  if (file_orb.min_fast) c.min_fast = *file_orb.min_fast;
  aie::slam_settings::apply(s, c);
  if (c.min_fast > c.ini_fast)
    throw std::runtime_error("ORB FAST thresholds: min " + std::to_string(c.min_fast) + " exceeds ini " +
                             std::to_string(c.ini_fast) + " once the mission (slam.*_fast_threshold) and " +
                             file_path + " (ORBextractor.*ThFAST) are combined");
  c.deterministic = c.deterministic || o.deterministic;
  c.localisation_only = o.localize;
  c.threaded = c.threaded && o.threaded_mapping && !c.deterministic;
  return c;
}

// The mission's outputs { }: a key that is not set keeps its default.
OutputSelection output_selection(const aie::v1::Outputs& m, const RunOptions& o) {
  OutputSelection s;
  if (m.has_trajectory()) s.trajectory = m.trajectory();
  if (m.has_map()) s.map = m.map();
  if (m.has_frames_csv()) s.frames_csv = m.frames_csv();
  if (m.has_enhanced_images()) s.enhanced_images = m.enhanced_images();
  s.enhanced_images = s.enhanced_images || o.save_enhanced;
  return s;
}

// The output folder, locked, and frames.csv started: RunError(output_error)
// when any of it cannot be made.
void open_outputs(OpenedRun& run, const RunOptions& o) {
  try {
    boost::system::error_code ec;
    fs::create_directories(o.out_dir, ec);
    if (ec) throw OutputError(o.out_dir + ": cannot create the output folder: " + ec.message());
    run.out = fs::path(o.out_dir);
    run.lock = std::make_unique<OutputFolderLock>(o.out_dir, o.force);
    if (!run.lock->held() && !o.quiet)
      std::cerr << "aie run: --force: writing into " << o.out_dir << " without its lock\n";
    if (run.outputs.enhanced_images) {
      fs::create_directories(run.out / "enhanced", ec);
      if (ec) throw OutputError((run.out / "enhanced").string() + ": cannot create the folder: " + ec.message());
    }
    if (run.outputs.frames_csv) run.frames_csv = std::make_unique<FramesCsv>((run.out / "frames.csv").string());
  } catch (const OutputError& e) {
    throw RunError(ExitStatus::output_error, e.what());
  }
}

}  // namespace

std::unique_ptr<OpenedRun> open_run(const RunOptions& o) {
  if (o.localize && o.load_map.empty())
    throw std::runtime_error("--localize needs --load-map: localisation only is against a loaded map");
  auto run = std::make_unique<OpenedRun>();
  run->mission = aie::host::load_mission(o.mission);
  // "Searched before the others" holds only for a folder that is there: a
  // mistyped one would otherwise leave the built-in copy of a plugin to run.
  for (const auto& p : o.plugin_paths) {
    boost::system::error_code ec;
    if (!fs::exists(p, ec)) throw std::runtime_error("--plugin-path " + p + ": no such file or directory");
  }
  const auto& isolation = run->mission.config.isolation();
  if (o.isolate_plugins || isolation.isolate_plugins()) {
    // The child discovers, validates and builds the chain, so that no plugin is loaded in this process.
    aie::isolation::IsolatedChain::Options io;
    io.mission = o.mission;
    io.plugin_paths = o.plugin_paths;
    io.strict = o.strict_plugins;
    io.frame_timeout_s = o.plugin_timeout_s > 0 ? o.plugin_timeout_s
                         : isolation.has_frame_timeout_s() ? isolation.frame_timeout_s()
                                                           : 2.0;
    if (!(io.frame_timeout_s > 0) || io.frame_timeout_s > 3600)
      throw std::runtime_error(run->mission.where("isolation.frame_timeout_s") +
                               "isolation.frame_timeout_s must be in (0, 3600] seconds");
    run->isolated = std::make_unique<aie::isolation::IsolatedChain>(io);
  } else {
    aie::host::PluginRegistry::Options ro;
    ro.extra_dirs = o.plugin_paths;
    for (const auto& d : run->mission.plugin_dirs()) ro.extra_dirs.push_back(d);
    run->registry = std::make_unique<aie::host::PluginRegistry>(aie::host::PluginRegistry::discover(ro));
    aie::host::validate_mission(run->mission, *run->registry);
    run->chain = std::make_unique<aie::host::EnhancementChain>(run->mission, *run->registry,
                                                               aie::host::EnhancementChain::Options{o.strict_plugins});
  }

  aie::dataset::OpenOptions dopts;
  dopts.fps = o.image_fps;
  dopts.skip_bad_frames = o.skip_bad_frames;
  run->sequence = aie::dataset::open_sequence(o.dataset, dopts);
  run->source_camera = pick_camera(o, run->mission, *run->sequence, run->camera_source);
  for (const auto& warning : aie::camera::calibration_warnings(run->source_camera))
    std::cerr << "aie run: camera calibration " << run->camera_source << ": warning: " << warning << '\n';
  // Every frame, the first included, must be of the size the camera calibrates.
  run->sequence->expect_frame_size(run->source_camera.width, run->source_camera.height, run->camera_source);
  // The settings file's other keys: Camera.newWidth/newHeight resize every
  // frame before the SLAM (after the enhancers, which see the images as
  // recorded), and ORBextractor.* configure the features.
  const auto settings = aie::camera::load_orbslam_settings(run->camera_source);
  run->resize = settings.resizes(run->source_camera);
  run->camera = settings.tracking_camera(run->source_camera);

  const auto& mission_slam = run->mission.config.slam();
  run->slam_config = slam_config(mission_slam, o, settings.orb, run->camera_source);
  if (!o.quiet)
    for (const auto& note : orb_override_notes(mission_slam, settings.orb, run->camera_source))
      std::cerr << "aie run: " << note << '\n';
  run->slam = std::make_unique<aie::slam::System>(run->camera, run->slam_config);
  if (!o.load_map.empty()) aie::slam::io::load_atlas(*run->slam, o.load_map);

  // Last, so that a refused input leaves the output folder as it was.
  run->outputs = output_selection(run->mission.config.outputs(), o);
  open_outputs(*run, o);
  return run;
}

}  // namespace aie::pipeline
