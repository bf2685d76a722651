// bench_slam: runs the SLAM core over a sequence and prints the figures the
// issue's targets are stated in (init time, tracked fraction, ATE RMS as a
// share of distance travelled, keyframes, map points, fps, peak RSS).
//   bench_slam --synthetic 400            the built-in textured room
//   bench_slam --tum DIR [--camera YAML]  a TUM folder (rgb.txt, groundtruth.txt, camera.yaml)
//   bench_slam --simulate DIR --frames N --condition normal --seed S
//                                         renders a pool sequence with aie_sim into DIR first
//   ... --blackout FROM:SECONDS           frames of that span replaced by black (relocalisation)
//   ... --kidnap AT:TO                    after frame AT the sequence goes on from frame TO
#include <boost/program_options.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <sys/resource.h>
#include <unistd.h>

#include "aie/camera/orbslam_settings.hpp"
#include "aie/dataset/sequence.hpp"
#include "aie/eval/trajectory.hpp"
#include "aie/slam/log.hpp"
#include "aie/slam/system.hpp"
#include "synthetic_scene.hpp"
#ifdef AIE_HAVE_SIM
#include "aie/sim/simulate.hpp"
#endif

namespace po = boost::program_options;
using aie::slam::StampedPose;

namespace {

struct Sequence {
  std::vector<double> timestamps;
  std::vector<std::string> images;  // empty for synthetic
  std::vector<StampedPose> truth;
};

// The project's readers, so that a malformed line of either file is refused naming it.
Sequence read_tum(const std::string& dir) {
  Sequence s;
  for (const auto& f : aie::dataset::read_tum_list(dir)) {
    s.timestamps.push_back(f.timestamp);
    s.images.push_back(f.path);
  }
  if (std::filesystem::exists(dir + "/groundtruth.txt"))
    for (const auto& g : aie::eval::read_tum(dir + "/groundtruth.txt").poses) {
      StampedPose p;
      p.timestamp = g.timestamp;
      p.T_world_cam = g.matrix();
      s.truth.push_back(p);
    }
  return s;
}

// CPU time of the calling thread: tracking cost without the other load on a shared machine.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

// Resident set size now (not the peak), from /proc/self/statm; 0 where unavailable.
double current_rss_mb() {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  if (!(statm >> pages_total >> pages_resident)) return 0;
  return pages_resident * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

double path_length(const std::vector<StampedPose>& poses) {
  double d = 0;
  for (size_t i = 1; i < poses.size(); ++i) d += (poses[i].T_world_cam.translation() - poses[i - 1].T_world_cam.translation()).norm();
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  po::options_description desc("bench_slam options");
  int synthetic = 0;
  std::string tum, camera_file;
  bool deterministic = false, quiet = false, no_wait = false, color = false;
  int features = 1000;
  aie::slam::Config defaults;
  int ba_window = defaults.local_ba_window, ba_iterations = defaults.local_ba_iterations;
  int busy_queue = defaults.busy_keyframe_queue;
  int rss_every = 0;
  double kf_ratio = defaults.keyframe_tracked_ratio;
  int revisit = defaults.revisit_keyframes;
  double revisit_distance = defaults.revisit_distance;
  double covered = defaults.keyframe_covered_ratio;
  int final_ba = defaults.final_ba_iterations;
  bool level0_only = !defaults.init_all_levels_fallback;
  bool orb_start = !defaults.pose_frames_before_init;
  int init_factor = defaults.init_feature_factor;
  double init_parallax = defaults.init_min_parallax_deg;
  double reloc_window = defaults.relocalisation_window_s;
  int loop_closing = defaults.loop_closing ? 1 : 0;
  std::string blackout, kidnap, log_level = "warn";
  std::string simulate_dir, condition = "normal", shape = "loop";
  int sim_frames = 600;
  uint64_t seed = 1;
  desc.add_options()("help", "show this help")("synthetic", po::value(&synthetic), "frames of the built-in room scene")(
      "tum", po::value(&tum), "TUM folder with rgb.txt (groundtruth.txt and camera.yaml optional)")(
      "camera", po::value(&camera_file), "ORB-SLAM3 camera YAML (default: DIR/camera.yaml)")(
      "features", po::value(&features)->default_value(1000), "ORB features per frame")(
      "deterministic", po::bool_switch(&deterministic), "synchronous local mapping, fixed seed")(
      "no-wait", po::bool_switch(&no_wait), "tracking never waits for a busy local mapping (live-camera rules)")(
      "quiet", po::bool_switch(&quiet), "no progress line")(
      "color", po::bool_switch(&color),
      "read images in colour and let the SLAM convert them, as aie run does (default: the decoder's gray)")(
      "ba-window", po::value(&ba_window)->default_value(ba_window), "local BA: covisible keyframes optimised")(
      "ba-iterations", po::value(&ba_iterations)->default_value(ba_iterations), "local BA: iterations of the second pass")(
      "busy-queue", po::value(&busy_queue)->default_value(busy_queue),
      "keyframes queued while local mapping is busy (0: none, ORB-SLAM's monocular rule)")(
      "kf-ratio", po::value(&kf_ratio)->default_value(kf_ratio),
      "keyframe when fewer than this share of the reference keyframe's points are tracked")(
      "covered", po::value(&covered)->default_value(covered),
      "no keyframe while more than this share of the tracked points are seen by 3 keyframes, one older than the BA window (0: off)")(
      "final-ba", po::value(&final_ba)->default_value(final_ba),
      "iterations of a BA over the whole map at the end (0: none)")(
      "level0-only", po::bool_switch(&level0_only),
      "match only pyramid level 0 before initialisation, even when it gives too few matches (ORB-SLAM3's rule)")(
      "init-factor", po::value(&init_factor)->default_value(init_factor),
      "features per frame before initialisation, as a multiple of --features (ORB-SLAM3: 5)")(
      "init-parallax", po::value(&init_parallax)->default_value(init_parallax),
      "least parallax of the two-view start, degrees")(
      "orb-start", po::bool_switch(&orb_start),
      "leave the frames before the initialising one unposed (ORB-SLAM3's trajectory starts there)")(
      "revisit", po::value(&revisit)->default_value(revisit),
      "keyframes near the frame's pose added to the local map (0: covisibility only)")(
      "revisit-distance", po::value(&revisit_distance)->default_value(revisit_distance),
      "how near, in median scene depths")(
      "reloc-window", po::value(&reloc_window)->default_value(reloc_window),
      "seconds a lost frame tries relocalisation before a new map (0: no relocalisation)")(
      "loop-closing", po::value(&loop_closing)->default_value(loop_closing), "1: close loops, 0: none")(
      "blackout", po::value(&blackout), "FROM:SECONDS: the frames of that span (s from the start) are black")(
      "kidnap", po::value(&kidnap), "AT:TO: after frame index AT the sequence goes on from frame index TO, timestamps continuing")(
      "log-level", po::value(&log_level)->default_value(log_level), "the SLAM log: trace, debug, info, warn, error, off")(
      "rss-every", po::value(&rss_every)->default_value(0),
      "print RSS, keyframes and map points every N frames (memory over long runs)")(
      "simulate", po::value(&simulate_dir), "render a simulated pool sequence into DIR (aie_sim), then run on it")(
      "frames", po::value(&sim_frames)->default_value(600), "frames to simulate (20 fps)")(
      "condition", po::value(&condition)->default_value("normal"), "simulator water condition")(
      "trajectory", po::value(&shape)->default_value("loop"), "simulator trajectory shape")(
      "seed", po::value(&seed)->default_value(1), "simulator seed");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, desc), vm);
    po::notify(vm);
  } catch (const std::exception& e) {
    std::cerr << "bench_slam: " << e.what() << "\n" << desc;
    return 2;
  }
  if (const auto level = aie::slam::log::parse_level(log_level)) {
    aie::slam::log::set_level(*level);
  } else {
    std::cerr << "bench_slam: --log-level: unknown level '" << log_level << "'\n";
    return 2;
  }
  if (!simulate_dir.empty()) {
#ifdef AIE_HAVE_SIM
    aie::sim::SimulateOptions sim;
    sim.out_dir = simulate_dir;
    sim.condition = condition;
    sim.seed = seed;
    sim.trajectory.frames = sim_frames;
    sim.trajectory.shape = shape;
    try {
      if (!std::filesystem::exists(simulate_dir + "/rgb.txt")) aie::sim::simulate_sequence(sim);
    } catch (const std::exception& e) {
      std::cerr << "bench_slam: simulate: " << e.what() << "\n";
      return 1;
    }
    tum = simulate_dir;
#else
    std::cerr << "bench_slam: built without the simulator (aie_sim)\n";
    return 2;
#endif
  }
  if (vm.count("help") || (synthetic <= 0 && tum.empty())) {
    std::cout << desc;
    return vm.count("help") ? 0 : 2;
  }
  try {
    Sequence seq;
    aie::camera::PinholeCamera camera = aie::slam::test::test_camera();
    std::unique_ptr<aie::slam::test::SyntheticRoom> room;
    aie::camera::OrbSlamSettings settings;
    bool resize = false;
    if (!tum.empty()) {
      seq = read_tum(tum);
      const std::string camera_path = camera_file.empty() ? tum + "/camera.yaml" : camera_file;
      camera = aie::camera::load_camera_yaml(camera_path);
      // As aie run: the settings file's ORBextractor.* and resize keys apply.
      settings = aie::camera::load_orbslam_settings(camera_path);
      resize = settings.resizes(camera);
      camera = settings.tracking_camera(camera);
    } else {
      room = std::make_unique<aie::slam::test::SyntheticRoom>(8, 8, 3, 7);
      seq.truth = aie::slam::test::circle_trajectory(synthetic, camera.fps, 1.0, 20.0);
      for (const auto& p : seq.truth) seq.timestamps.push_back(p.timestamp);
    }
    // A kidnapping replays the sequence out of order at the same frame rate:
    // order[k] is the source frame of the k-th tracked one.
    const std::vector<StampedPose> room_truth = seq.truth;  // by source frame (the room renders from it)
    std::vector<size_t> order;
    for (size_t i = 0; i < seq.timestamps.size(); ++i) order.push_back(i);
    if (!kidnap.empty()) {
      const auto colon = kidnap.find(':');
      if (colon == std::string::npos) throw std::runtime_error("--kidnap: expected AT:TO");
      const size_t at = std::stoul(kidnap.substr(0, colon)), to = std::stoul(kidnap.substr(colon + 1));
      if (at >= order.size() || to >= order.size()) throw std::runtime_error("--kidnap: frame index out of range");
      order.resize(at);
      for (size_t i = to; i < seq.timestamps.size(); ++i) order.push_back(i);
      const double dt = seq.timestamps.size() > 1 ? seq.timestamps[1] - seq.timestamps[0] : 0.05;
      std::vector<StampedPose> truth;
      for (size_t k = 0; k < order.size(); ++k) {
        const double source_t = seq.timestamps[order[k]];
        for (const auto& p : seq.truth)
          if (std::abs(p.timestamp - source_t) < 1e-3) {
            truth.push_back({seq.timestamps[0] + k * dt, p.T_world_cam, 0});
            break;
          }
      }
      seq.truth = truth;
    }
    double black_from = 0, black_to = -1;
    if (!blackout.empty()) {
      const auto colon = blackout.find(':');
      if (colon == std::string::npos) throw std::runtime_error("--blackout: expected FROM:SECONDS");
      black_from = std::stod(blackout.substr(0, colon));
      black_to = black_from + std::stod(blackout.substr(colon + 1));
    }
    aie::slam::Config config;
    config.relocalisation_window_s = reloc_window;
    config.loop_closing = loop_closing != 0;
    // --features given wins over the file's ORBextractor.nFeatures.
    config.features = vm["features"].defaulted() && settings.orb.features ? *settings.orb.features : features;
    config.levels = settings.orb.levels.value_or(config.levels);
    config.scale_factor = settings.orb.scale_factor.value_or(config.scale_factor);
    config.ini_fast = settings.orb.ini_fast.value_or(config.ini_fast);
    config.min_fast = settings.orb.min_fast.value_or(config.min_fast);
    config.deterministic = deterministic;
    config.local_ba_window = ba_window;
    config.local_ba_iterations = ba_iterations;
    config.busy_keyframe_queue = busy_queue;
    config.wait_for_local_mapping = !no_wait;
    config.keyframe_tracked_ratio = kf_ratio;
    config.revisit_keyframes = revisit;
    config.revisit_distance = revisit_distance;
    config.keyframe_covered_ratio = covered;
    config.final_ba_iterations = final_ba;
    config.init_all_levels_fallback = !level0_only;
    config.pose_frames_before_init = !orb_start;
    config.init_feature_factor = init_factor;
    config.init_min_parallax_deg = init_parallax;
    aie::slam::System slam(camera, config);
    const bool tty = isatty(STDERR_FILENO) && !quiet;
    double track_seconds = 0;
    std::vector<double> per_frame_ms, per_frame_cpu_ms;
    const auto start = std::chrono::steady_clock::now();
    const double dt = seq.timestamps.size() > 1 ? seq.timestamps[1] - seq.timestamps[0] : 0.05;
    int first_good_after_blackout = -1, back_after_blackout = -1;
    for (size_t k = 0; k < order.size(); ++k) {
      const size_t i = order[k];
      const double t = kidnap.empty() ? seq.timestamps[i] : seq.timestamps[0] + k * dt;
      cv::Mat image = room ? room->render(camera, room_truth[i].T_world_cam) : cv::imread(seq.images[i], color ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
      if (image.empty()) throw std::runtime_error(seq.images[i] + ": cannot read image");
      if (resize) cv::resize(image, image, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_LINEAR);
      const double since_start = t - seq.timestamps[0];
      const bool black = since_start >= black_from && since_start < black_to;
      if (black) image.setTo(0);
      if (!black && black_to > 0 && since_start >= black_to && first_good_after_blackout < 0)
        first_good_after_blackout = static_cast<int>(k);
      const auto t0 = std::chrono::steady_clock::now();
      const double cpu0 = thread_cpu_ms();
      const auto r = slam.track(image, t);
      if (first_good_after_blackout >= 0 && back_after_blackout < 0 && r.state == aie::slam::TrackingState::Ok)
        back_after_blackout = static_cast<int>(k);
      per_frame_cpu_ms.push_back(thread_cpu_ms() - cpu0);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      per_frame_ms.push_back(ms);
      track_seconds += ms / 1000.0;
      if (rss_every > 0 && (k + 1) % rss_every == 0) {
        const auto st = slam.stats();
        std::printf("rss frame %zu t %.1f s: rss %.1f MB peak %.1f MB keyframes %d (culled %d) map_points %d\n", k + 1,
                    t - seq.timestamps[0], current_rss_mb(), peak_rss_mb(), st.keyframes,
                    st.keyframes_culled, st.map_points);
        std::fflush(stdout);
      }
      if (tty && (k % 10 == 0 || k + 1 == order.size())) {
        const double fps = (k + 1) / track_seconds;
        std::fprintf(stderr, "\rframe %zu/%zu  %.1f fps  state %s  inliers %d   ", k + 1, order.size(), fps,
                     aie::slam::to_string(r.state), r.inliers);
      }
    }
    slam.shutdown();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (tty) std::fprintf(stderr, "\n");
    const auto stats = slam.stats();
    const auto traj = slam.trajectory();
    std::sort(per_frame_ms.begin(), per_frame_ms.end());
    std::sort(per_frame_cpu_ms.begin(), per_frame_cpu_ms.end());
    std::printf("frames               %d\n", stats.frames);
    std::printf("frames_tracked       %d (%.1f%%)\n", stats.frames_tracked, 100.0 * stats.frames_tracked / std::max(1, stats.frames));
    std::printf("init_time_s          %.3f\n", stats.init_time_s);
    std::printf("frames_posed_after_init %d\n", stats.frames_posed_after_init);
    std::printf("maps                 %d\n", stats.maps);
    std::printf("keyframes            %d (culled %d)\n", stats.keyframes, stats.keyframes_culled);
    std::printf("map_points           %d (culled %d)\n", stats.map_points, stats.map_points_culled);
    std::printf("local_ba_aborted     %d\n", stats.local_ba_aborted);
    for (const auto& [step, t] : stats.step_times_ms)
      std::printf("step %-28s %8.1f ms total %6d calls %7.2f ms/call\n", step.c_str(), t.first, t.second, t.first / std::max(1, t.second));
    for (const auto& [reason, n] : stats.init_failures) std::printf("init_failure %-20s %d\n", reason.c_str(), n);
    std::printf("init_all_level_attempts %d\n", stats.init_all_level_attempts);
    std::printf("relocalisations      %zu (attempts %d, keyframes indexed %d)\n", stats.relocalisations.size(),
                stats.relocalisation_attempts, stats.keyframes_indexed);
    for (const auto& e : stats.relocalisations)
      std::printf("relocalisation       at %.2f s into map %llu%s after %d frames (%.2f s) lost\n", e.timestamp,
                  static_cast<unsigned long long>(e.map_id), e.other_map ? " (another map)" : "", e.frames_lost,
                  e.seconds_lost);
    std::printf("loops_closed         %zu (%.2f s in loop closing)\n", stats.loops.size(), stats.loop_closing_s);
    for (const auto& l : stats.loops)
      std::printf("loop                 at %.2f s keyframe %llu with %llu, %d inliers, %d matches, scale %.3f\n",
                  l.timestamp, static_cast<unsigned long long>(l.keyframe_id),
                  static_cast<unsigned long long>(l.loop_keyframe_id), l.inliers, l.matches, l.scale);
    if (first_good_after_blackout >= 0)
      std::printf("blackout_return_s    %s\n", back_after_blackout < 0 ? "never"
                  : std::to_string((back_after_blackout - first_good_after_blackout) * dt).c_str());
    std::printf("track_ms_median      %.1f wall, %.1f cpu of the tracking thread\n", per_frame_ms[per_frame_ms.size() / 2],
                per_frame_cpu_ms[per_frame_cpu_ms.size() / 2]);
    std::printf("track_fps            %.1f (track() calls only; wall incl. rendering %.1f s)\n", stats.frames / track_seconds, wall);
    std::printf("peak_rss_mb          %.0f\n", peak_rss_mb());
    if (!seq.truth.empty()) {
      // The map with the most frames is the one evaluated (part 1 has no merging).
      std::map<uint64_t, std::vector<StampedPose>> by_map;
      for (const auto& p : traj) by_map[p.map_id].push_back(p);
      std::vector<StampedPose> best;
      for (auto& [id, v] : by_map)
        if (v.size() > best.size()) best = v;
      int matched = 0;
      const double ate = aie::slam::test::ate_rms_sim3(best, seq.truth, &matched);
      const double length = path_length(seq.truth);
      if (matched < 3)
        std::printf("ate_rms_m            n/a (%d tracked poses)\n", matched);
      else
        std::printf("ate_rms_m            %.4f over %d poses (%.3f%% of %.2f m travelled)\n", ate, matched, 100.0 * ate / length, length);
      // Drift diagnosis: the same alignment over the first 10, 20, ... s only, and
      // over separate 5 s windows (local accuracy, no drift between windows).
      if (matched >= 3 && !best.empty()) {
        std::printf("ate_rms_prefix_mm   ");
        for (double span = 10; span < best.back().timestamp - best.front().timestamp + 10; span += 10) {
          std::vector<StampedPose> prefix;
          for (const auto& p : best)
            if (p.timestamp < best.front().timestamp + span) prefix.push_back(p);
          std::printf(" %.0fs:%.2f", span, 1e3 * aie::slam::test::ate_rms_sim3(prefix, seq.truth, nullptr));
        }
        double window_sum = 0;
        int windows = 0;
        for (double t0 = best.front().timestamp; t0 < best.back().timestamp; t0 += 5) {
          std::vector<StampedPose> w;
          for (const auto& p : best)
            if (p.timestamp >= t0 && p.timestamp < t0 + 5) w.push_back(p);
          if (w.size() < 20) continue;
          window_sum += aie::slam::test::ate_rms_sim3(w, seq.truth, nullptr);
          ++windows;
        }
        std::printf("\nate_rms_5s_windows_mm %.2f (mean of %d)\n", windows ? 1e3 * window_sum / windows : 0.0, windows);
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "bench_slam: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
