#include "aie/slam/system.hpp"

#include <atomic>
#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "aie/slam/data/atlas_transfer.hpp"
#include "aie/slam/data/keyframe_database.hpp"
#include "aie/slam/data/map.hpp"
#include "aie/slam/feature/orb_extractor.hpp"
#include "aie/slam/log.hpp"
#include "aie/slam/module/local_mapping.hpp"
#include "aie/slam/module/loop_closing.hpp"
#include "aie/slam/module/relocalizer.hpp"
#include "aie/slam/module/tracking.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"

namespace aie::slam {

namespace {

Config checked(Config c) {
  if (c.init_min_matches < 8) throw std::invalid_argument("slam config: init_min_matches must be >= 8");
  if (c.init_min_features < c.init_min_matches)
    throw std::invalid_argument("slam config: init_min_features must be >= init_min_matches");
  if (c.min_tracked_inliers < 10) throw std::invalid_argument("slam config: min_tracked_inliers must be >= 10");
  if (c.local_ba_window < 1) throw std::invalid_argument("slam config: local_ba_window must be >= 1");
  if (!(c.coarse_start_parallax_power >= 0 && c.coarse_start_parallax_power <= 4))
    throw std::invalid_argument("slam config: coarse_start_parallax_power must be in [0, 4]");
  if (c.local_ba_iterations < 0) throw std::invalid_argument("slam config: local_ba_iterations must be >= 0");
  if (c.final_ba_iterations < 0) throw std::invalid_argument("slam config: final_ba_iterations must be >= 0");
  if (c.final_ba_max_keyframes < 1) throw std::invalid_argument("slam config: final_ba_max_keyframes must be >= 1");
  if (!(c.keyframe_tracked_ratio > 0 && c.keyframe_tracked_ratio <= 1))
    throw std::invalid_argument("slam config: keyframe_tracked_ratio must be in (0, 1]");
  if (c.busy_keyframe_queue < 0) throw std::invalid_argument("slam config: busy_keyframe_queue must be >= 0");
  if (c.busy_frames_after_keyframe < 0)
    throw std::invalid_argument("slam config: busy_frames_after_keyframe must be >= 0");
  if (!(c.keyframe_covered_ratio >= 0 && c.keyframe_covered_ratio <= 1))
    throw std::invalid_argument("slam config: keyframe_covered_ratio must be in [0, 1]");
  if (c.revisit_keyframes < 0) throw std::invalid_argument("slam config: revisit_keyframes must be >= 0");
  if (!(c.revisit_distance > 0)) throw std::invalid_argument("slam config: revisit_distance must be > 0");
  if (!(c.revisit_max_angle_deg > 0 && c.revisit_max_angle_deg < 90))
    throw std::invalid_argument("slam config: revisit_max_angle_deg must be in (0, 90)");
  if (!(c.init_min_parallax_deg > 0 && c.init_min_parallax_deg < 90))
    throw std::invalid_argument("slam config: init_min_parallax_deg must be in (0, 90)");
  if (!(c.init_min_parallax_deg_enhanced >= 0 && c.init_min_parallax_deg_enhanced < 90))
    throw std::invalid_argument("slam config: init_min_parallax_deg_enhanced must be in [0, 90)");
  if (c.init_ransac_iterations < 1) throw std::invalid_argument("slam config: init_ransac_iterations must be >= 1");
  if (c.init_feature_factor < 1 || c.init_feature_factor > 8)
    throw std::invalid_argument("slam config: init_feature_factor must be in [1, 8]");
  if (!(c.relocalisation_window_s >= 0)) throw std::invalid_argument("slam config: relocalisation_window_s must be >= 0");
  if (c.relocalisation_min_inliers < 10)
    throw std::invalid_argument("slam config: relocalisation_min_inliers must be >= 10");
  if (c.deterministic) c.threaded = false;
  return c;
}

// One copy of each vocabulary per process: systems are often made one after
// another (tests, benchmarks), and loading costs tens of milliseconds.
Mutex vocabulary_cache_mutex;
std::map<std::string, std::shared_ptr<const aie::place::Vocabulary>> vocabulary_cache
    AIE_GUARDED_BY(vocabulary_cache_mutex);

std::shared_ptr<const aie::place::Vocabulary> cached_vocabulary(const std::string& path) {
  MutexLock lock(vocabulary_cache_mutex);
  auto& slot = vocabulary_cache[path];
  if (!slot) slot = std::make_shared<const aie::place::Vocabulary>(aie::place::Vocabulary::load(path));
  return slot;
}

// The vocabulary relocalisation uses: Config::vocabulary, or the shipped one
// from the build tree or the install; null when relocalisation is off or no
// shipped file is found.
std::shared_ptr<const aie::place::Vocabulary> load_vocabulary(const Config& c) {
  if (c.relocalisation_window_s <= 0 && !c.loop_closing) return nullptr;
  if (!c.vocabulary.empty()) {
    try {
      return cached_vocabulary(c.vocabulary);
    } catch (const aie::place::VocabularyError& e) {
      throw std::invalid_argument(std::string("slam config: vocabulary: ") + e.what());
    }
  }
  for (const char* path : {AIE_SLAM_VOCABULARY_BUILD, AIE_SLAM_VOCABULARY_INSTALL}) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) continue;
    try {
      return cached_vocabulary(path);
    } catch (const aie::place::VocabularyError& e) {
      log::writef(log::Level::warn, "slam: %s; relocalisation is off", e.what());
      return nullptr;
    }
  }
  log::writef(log::Level::warn, "slam: no vocabulary at %s or %s; relocalisation is off", AIE_SLAM_VOCABULARY_BUILD,
              AIE_SLAM_VOCABULARY_INSTALL);
  return nullptr;
}

OrbParams orb_params(const Config& c, int feature_factor = 1) {
  OrbParams p;
  p.features = c.features * feature_factor;
  p.levels = c.levels;
  p.scale_factor = c.scale_factor;
  p.ini_fast = c.ini_fast;
  p.min_fast = c.min_fast;
  return p;
}

}  // namespace

struct System::Impl {
  Impl(const aie::camera::PinholeCamera& cam, const Config& cfg)
      : config(checked(cfg)),
        camera(std::make_shared<CameraGeometry>(cam)),
        pyramid(std::make_shared<ScalePyramid>(config.levels, config.scale_factor)),
        extractor(orb_params(config)),
        init_extractor(orb_params(config, config.init_feature_factor)),
        vocabulary(load_vocabulary(config)),
        database(vocabulary ? std::make_unique<KeyFrameDatabase>(vocabulary->word_count()) : nullptr),
        relocalizer(vocabulary ? std::make_unique<Relocalizer>(*vocabulary, *database, config.relocalisation_min_inliers)
                               : nullptr),
        local_mapping(config, atlas, times, database.get(), vocabulary.get()),
        tracking(config, atlas, local_mapping, cam.fps, times, relocalizer.get()),
        loop_closing(config.loop_closing && database
                         ? std::make_unique<LoopClosing>(
                               config, times, *database, local_mapping, atlas,
                               [this](const std::shared_ptr<Map>& from, const std::shared_ptr<Map>& into, double scale)
                                   AIE_REQUIRES(map_data) { tracking.map_merged(from, into, scale); })
                         : nullptr) {
    if (loop_closing) loop_closing->set_frame_counter(&frames_taken);
    if (loop_closing)
      local_mapping.set_keyframe_listener([this](const std::shared_ptr<Map>& map, const std::shared_ptr<KeyFrame>& kf) {
        loop_closing->insert(map, kf);
      });
    local_mapping.start_thread();
    if (loop_closing) loop_closing->start_thread();
  }
  Config config;
  std::shared_ptr<const CameraGeometry> camera;
  std::shared_ptr<const ScalePyramid> pyramid;
  OrbExtractor extractor;
  OrbExtractor init_extractor;  // more features while initialising (as ORB-SLAM does)
  StepTimes times;
  Atlas atlas;
  // Declared before local mapping, whose thread adds to the database until it is joined.
  std::shared_ptr<const aie::place::Vocabulary> vocabulary;
  std::unique_ptr<KeyFrameDatabase> database;
  std::unique_ptr<Relocalizer> relocalizer;
  LocalMapping local_mapping;
  Tracking tracking;
  std::atomic<uint64_t> frames_taken{0};  // frames tracking has finished, read by the loop thread's global BA (declared before it)
  // Fed by local mapping; stopped before it in ~Impl (declared after it).
  std::unique_ptr<LoopClosing> loop_closing;
  uint64_t next_frame_id = 0;
  double last_timestamp = -1e300;
  std::atomic<int> final_ba_skipped_maps{0};  // written by shutdown(), read by stats() from any thread
  int keyframes_loaded = 0;                    // adopt_atlas()
  bool shut_down = false;
};

System::System(const aie::camera::PinholeCamera& camera, const Config& config)
    : impl_(std::make_unique<Impl>(camera, config)) {}

System::~System() { shutdown(); }

TrackResult System::track(const cv::Mat& image, double timestamp, const FrameInfo& info) {
  Impl& s = *impl_;
  if (s.shut_down) throw std::logic_error("System::track after shutdown()");
  if (image.empty()) throw std::invalid_argument("System::track: empty image");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3 && image.channels() != 4))
    throw std::invalid_argument("System::track: expected an 8-bit gray, BGR or BGRA image");
  if (image.cols != s.camera->camera.width || image.rows != s.camera->camera.height)
    throw std::invalid_argument("System::track: image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                " but the camera is " + std::to_string(s.camera->camera.width) + "x" +
                                std::to_string(s.camera->camera.height));
  if (!(timestamp > s.last_timestamp)) throw std::invalid_argument("System::track: timestamps must increase");
  s.last_timestamp = timestamp;
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else
    gray = image;

  auto features = std::make_shared<Features>();
  const OrbExtractor& extractor = s.tracking.wants_init_features() ? s.init_extractor : s.extractor;
  {
    ScopedStep step(s.times, "extract_orb");
    extractor.extract(gray, features->keypoints, features->descriptors);
  }
  features->undistorted.reserve(features->keypoints.size());
  const bool distorted = s.camera->camera.has_distortion();
  for (const auto& kp : features->keypoints) {
    const Eigen::Vector2d px(kp.pt.x, kp.pt.y);
    features->undistorted.push_back(distorted ? s.camera->camera.undistort(px) : px);
  }
  features->grid.build(features->undistorted, *s.camera);

  Frame frame;
  frame.id = s.next_frame_id++;
  frame.timestamp = timestamp;
  frame.camera = s.camera;
  frame.pyramid = s.pyramid;
  frame.features = features;
  frame.enhanced = info.enhanced;
  TrackResult result = [&] {
    ScopedStep step(s.times, "track_total");
    return s.tracking.track(std::move(frame));
  }();
  ++s.frames_taken;
  if (!s.config.threaded) {
    s.local_mapping.process_pending();
    if (s.loop_closing) s.loop_closing->process_pending();
  }
  return result;
}

void System::shutdown() {
  if (!impl_ || impl_->shut_down) return;
  impl_->local_mapping.stop();
  if (impl_->loop_closing) impl_->loop_closing->stop();  // after local mapping, which feeds it
  impl_->shut_down = true;
  // One BA over each whole map: local BA never moves the first lap again once
  // the second re-observes it; trajectory() follows through the keyframes.
  // Localisation only: the loaded map stays as it was.
  if (impl_->config.final_ba_iterations > 0 && !impl_->config.localisation_only) {
    ScopedStep step(impl_->times, "final_ba");
    for (const auto& map : impl_->atlas.maps()) {
      BundleAdjuster ba;
      {
        MapLock lock(map->mutex);
        if (map->keyframes().size() < 3) continue;
        if (map->keyframes().size() > static_cast<size_t>(impl_->config.final_ba_max_keyframes)) {
          ++impl_->final_ba_skipped_maps;
          continue;
        }
        ba.collect_global(*map);
      }
      ba.solve(5, impl_->config.final_ba_iterations);
      MapLock lock(map->mutex);
      ba.apply(*map);
    }
  }
}

std::vector<StampedPose> System::trajectory() const {
  std::vector<StampedPose> out;
  for (const auto& r : impl_->tracking.records()) {
    if (!r.tracked || !r.map || !r.reference) continue;
    MapLock lock(r.map->mutex);
    const Eigen::Isometry3d T_cw = r.T_c_ref * r.reference->pose_cw();
    out.push_back({r.timestamp, T_cw.inverse(), r.map->id});
  }
  return out;
}

std::vector<StampedPose> System::keyframe_trajectory() const {
  std::vector<StampedPose> out;
  for (const auto& map : impl_->atlas.maps()) {
    MapLock lock(map->mutex);
    for (const auto& [kid, kf] : map->keyframes())
      if (!kf->bad) out.push_back({kf->timestamp, kf->T_cw.inverse(), map->id});
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.timestamp < b.timestamp; });
  return out;
}

std::vector<Eigen::Vector3d> System::map_points() const {
  std::vector<Eigen::Vector3d> out;
  for (const auto& map : impl_->atlas.maps()) {
    MapLock lock(map->mutex);
    for (const auto& [pid, mp] : map->points())
      if (!mp->bad) out.push_back(mp->position);
  }
  return out;
}

Stats System::stats() const {
  Stats st = impl_->tracking.stats();
  st.keyframes = st.map_points = st.keyframes_culled = st.map_points_culled = 0;
  for (const auto& map : impl_->atlas.maps()) {
    MapLock lock(map->mutex);
    st.keyframes += static_cast<int>(map->keyframes().size());
    st.map_points += static_cast<int>(map->points().size());
    st.keyframes_culled += map->keyframes_culled;
    st.map_points_culled += map->points_culled;
  }
  st.maps = static_cast<int>(impl_->atlas.map_count());
  st.local_ba_aborted = impl_->local_mapping.local_ba_aborted();
  st.final_ba_skipped_maps = impl_->final_ba_skipped_maps;
  st.step_times_ms = impl_->times.totals();
  st.keyframes_indexed = impl_->database ? static_cast<int>(impl_->database->size()) : 0;
  if (impl_->loop_closing) {
    st.loops = impl_->loop_closing->loops();
    st.loops_refused = impl_->loop_closing->refused();
    st.merges = impl_->loop_closing->merges();
    st.merges_refused = impl_->loop_closing->merges_refused();
    st.global_bas = impl_->loop_closing->global_bas();
  }
  // Maps created: a merge removes one from the atlas.
  st.maps += static_cast<int>(st.merges.size());
  for (const char* step : {"loop_detect", "loop_correct", "merge_detect", "merge_correct"})
    if (auto it = st.step_times_ms.find(step); it != st.step_times_ms.end()) st.loop_closing_s += it->second.first / 1000.0;
  st.keyframes_loaded = impl_->keyframes_loaded;
  if (auto it = st.step_times_ms.find(kWaitForMappingStep); it != st.step_times_ms.end())
    st.mapping_wait_s = it->second.first / 1000.0;
  return st;
}

AtlasSnapshot System::export_atlas() const {
  AtlasSnapshot a = snapshot_atlas(impl_->atlas);
  a.camera = impl_->camera->camera;
  const Config& c = impl_->config;
  a.features = {c.features, c.levels, c.scale_factor, c.ini_fast, c.min_fast};
  a.vocabulary_hash = impl_->vocabulary ? impl_->vocabulary->hash() : 0;
  a.vocabulary_words = impl_->vocabulary ? impl_->vocabulary->word_count() : 0;
  return a;
}

void System::adopt_atlas(const AtlasSnapshot& atlas) {
  Impl& s = *impl_;
  if (s.next_frame_id > 0 || s.shut_down) throw std::logic_error("System::adopt_atlas after the first frame");
  if (std::string why = validate(atlas); !why.empty()) throw AtlasMismatch(why);
  if (std::string why = incompatibility(atlas, s.camera->camera, s.config, s.vocabulary.get()); !why.empty())
    throw AtlasMismatch(why);
  s.keyframes_loaded = restore_atlas(atlas, s.atlas, s.camera, s.pyramid, s.vocabulary.get(), s.database.get());
  s.tracking.start_lost_in_loaded_atlas();
}

}  // namespace aie::slam
