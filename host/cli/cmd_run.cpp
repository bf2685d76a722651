// aie run: a mission over a dataset — enhancement chain, SLAM, outputs.
#include <cmath>
#include <iomanip>
#include <iostream>

#include "aie/pipeline/run.hpp"
#include "aie/pipeline/stop_signals.hpp"
#include "command.hpp"
#include "common.hpp"

namespace {

using aie::pipeline::ExitStatus;

// The exit codes, for --help and the README's table.
const char* kExitCodes =
    "exit codes (metrics.json says the same: completed, stop_reason, exit_code, exit_status, error):\n"
    "  0    complete and initialised\n"
    "  1    an unforeseen error (an exception in the SLAM)\n"
    "  2    usage: a bad command line\n"
    "  3    bad input: mission, camera, dataset or --load-map file refused before the first frame, a bad frame under\n"
    "       --fail-on-bad-frame, or no frame could be read\n"
    "  4    never initialised: every frame went through, no map was made\n"
    "  5    plugin failure: a plugin failed under --strict, or every enhancement failed\n"
    "  6    output error: an output could not be written, or --out is in use by another run\n"
    "  130  interrupted (SIGINT, Ctrl-C); 143 terminated (SIGTERM): the run stops at the next frame and\n"
    "       writes what it has; a second signal ends it at once\n";

// The summary lines on stdout.
void print_summary(const aie::pipeline::RunSummary& s, const std::string& out_dir) {
  std::cout << std::fixed << std::setprecision(3);
  std::cout << "frames " << s.frames_total << ", tracked " << s.frames_tracked << " ("
            << (s.frames_total ? 100.0 * s.frames_tracked / s.frames_total : 0.0) << "%)";
  if (s.frames_skipped) std::cout << ", skipped " << s.frames_skipped;
  std::cout << "\n";
  if (s.keyframes_loaded > 0) {
    std::cout << "loaded " << s.keyframes_loaded << " keyframes; ";
    if (s.localised_after_s >= 0)
      std::cout << "relocalised in them after " << s.localised_after_s << " s of data\n";
    else
      std::cout << "never relocalised in them\n";
  }
  if (s.init_time_s >= 0)
    std::cout << "initialised after " << s.init_time_s << " s of data; tracking " << s.tracking_duration_s << " s\n";
  else if (s.keyframes_loaded == 0)
    std::cout << "never initialised: see init_failures in " << out_dir << "/metrics.json\n";
  std::cout << "keyframes " << s.keyframes << ", map points " << s.map_points << ", maps " << s.maps << "\n";
  std::cout << std::setprecision(1) << "fps " << s.fps << ", peak RSS " << s.peak_rss_mb << " MiB\n";
  if (s.waits_for_local_mapping)
    std::cout << "tracking waited " << s.mapping_wait_s << " s for local mapping (recorded data; "
              << "slam { live_camera: true } never waits)\n";
  if (!s.labels.empty()) {
    std::cout << "labels:";
    for (const auto& [l, c] : s.labels) std::cout << ' ' << l << ' ' << c;
    std::cout << '\n';
  }
  if (s.has_ate)
    std::cout << std::setprecision(4) << "ATE RMS " << s.ate.ate.rms << " m, mean " << s.ate.ate.mean
              << " m (Sim(3)-aligned, " << s.ate.matched << " poses; "
              << (s.distance_travelled_m > 0 ? 100.0 * s.ate.ate.rms / s.distance_travelled_m : 0.0) << "% of "
              << s.distance_travelled_m << " m travelled)\n";
  if (s.has_ate && !s.window_ate.rms.empty())
    std::cout << std::setprecision(4) << "over " << s.window_ate.rms.size() << " windows of "
              << aie::pipeline::kErrorWindowS << " s, each aligned alone: ATE RMS median "
              << s.window_ate.stats.median << " m, worst " << s.window_ate.stats.max << " m\n";
  if (s.has_ate && std::isfinite(s.ate.scale_drift))
    std::cout << std::setprecision(3) << "scale drift " << s.ate.scale_drift
              << " (the last third's size over the first third's; 1: none)\n";
  if (s.has_init_error)
    std::cout << std::setprecision(2) << "first two keyframes against the truth: rotation "
              << s.init_error.rotation_deg << " deg, direction " << s.init_error.direction_deg << " deg\n";
  std::cout << "outputs in " << out_dir << ":";
  for (const auto& f : s.files_written) std::cout << ' ' << f;
  if (s.files_written.empty()) std::cout << " none";
  std::cout << '\n';
}

int run_run(int argc, char** argv) {
  namespace po = aie::cli::po;
  po::options_description desc("aie run");
  desc.add_options()("help,h", "show this help")(
      "mission", po::value<std::string>()->default_value("default"), "mission file or shipped name")(
      "dataset", po::value<std::string>()->required(), "TUM-style folder, EuRoC folder, image folder or video file")(
      "out", po::value<std::string>()->required(), "output directory")(
      "camera", po::value<std::string>(), "ORB-SLAM3 camera YAML (else the mission's, else the dataset's camera.yaml)")(
      "fps", po::value<double>()->default_value(0), "frame rate of a plain image folder")(
      "fail-on-bad-frame", "stop at a missing or corrupt frame (default: report it and skip it)")(
      "strict", "stop when a plugin fails on a frame (default: the frame goes to SLAM unenhanced, and is counted)")(
      "isolate-plugins",
      "run the classifier, fusion and enhancers in a child process: a plugin that crashes, aborts, exits or "
      "overruns --plugin-timeout costs its frame (SLAM gets it unenhanced, the child is restarted), not the run")(
      "plugin-timeout", po::value<double>(),
      "seconds the isolated chain may take for one frame (default: the mission's isolation.frame_timeout_s, else 2)")(
      "deterministic", "seeded, ordered, synchronous local mapping: the same input gives the same trajectory")(
      "sync-mapping", "local mapping in the tracking thread (not real time)")(
      "max-frames", po::value<int64_t>()->default_value(-1), "stop after this many frames")(
      "save-enhanced", "also write the enhanced frames to OUT/enhanced/ (as outputs { enhanced_images: true })")(
      "checkpoint-every", po::value<double>()->default_value(1.0, "1"),
      "seconds between rewrites of trajectory.txt and keyframes.txt during the run (0: every frame)")(
      "force", "write into an --out that another run is writing into (refused by default)")(
      "save-map", po::value<std::string>(),
      "write the whole atlas to FILE after the run (also a stopped one): keyframes, points, graph, camera, "
      "vocabulary hash")(
      "load-map", po::value<std::string>(),
      "start in FILE's atlas: the first frames relocalise against it (a map file of the same camera and "
      "vocabulary; another is refused with exit 3)")(
      "localize", "with --load-map: localisation only, no keyframe is made and the map stays as loaded")(
      "quiet,q", "no progress line, no summary");
  aie::cli::add_plugin_options(desc);
  po::variables_map vm;
  int rc = 0;
  const std::string usage =
      "aie run --mission M --dataset D --out O [--camera FILE] [--deterministic] [--save-map F] [--load-map F "
      "[--localize]]";
  if (!aie::cli::parse_command_line(argc, argv, desc, nullptr, vm, usage, &rc)) {
    if (vm.count("help")) std::cout << kExitCodes;
    return rc;
  }

  aie::pipeline::RunOptions o;
  o.mission = vm["mission"].as<std::string>();
  o.dataset = vm["dataset"].as<std::string>();
  o.out_dir = vm["out"].as<std::string>();
  if (vm.count("camera")) o.camera = vm["camera"].as<std::string>();
  if (vm.count("plugin-path")) o.plugin_paths = vm["plugin-path"].as<std::vector<std::string>>();
  o.image_fps = vm["fps"].as<double>();
  o.skip_bad_frames = !vm.count("fail-on-bad-frame");
  o.strict_plugins = vm.count("strict") > 0;
  o.isolate_plugins = vm.count("isolate-plugins") > 0;
  if (vm.count("plugin-timeout")) {
    o.plugin_timeout_s = vm["plugin-timeout"].as<double>();
    if (!(o.plugin_timeout_s > 0)) {
      std::cerr << "aie run: --plugin-timeout wants seconds > 0\n";
      return 2;
    }
    o.isolate_plugins = true;  // the limit exists only for the isolated chain
  }
  o.deterministic = vm.count("deterministic") > 0;
  o.threaded_mapping = !vm.count("sync-mapping");
  o.max_frames = vm["max-frames"].as<int64_t>();
  o.save_enhanced = vm.count("save-enhanced") > 0;
  o.quiet = vm.count("quiet") > 0;
  o.progress = !o.quiet && aie::cli::stderr_is_terminal();
  o.force = vm.count("force") > 0;
  if (vm.count("save-map")) o.save_map = vm["save-map"].as<std::string>();
  if (vm.count("load-map")) o.load_map = vm["load-map"].as<std::string>();
  o.localize = vm.count("localize") > 0;
  if (o.localize && o.load_map.empty()) {
    std::cerr << "aie run: --localize needs --load-map FILE\n";
    return exit_code(ExitStatus::usage);
  }
  o.checkpoint_interval_s = vm["checkpoint-every"].as<double>();
  if (!(o.checkpoint_interval_s >= 0)) {
    std::cerr << "aie run: --checkpoint-every wants seconds >= 0\n";
    return exit_code(ExitStatus::usage);
  }
  const aie::pipeline::StopSignals signals;
  o.stop_signal = &signals.received();
  try {
    const auto s = aie::pipeline::run(o);
    if (!o.quiet) print_summary(s, o.out_dir);
    if (s.status != ExitStatus::ok) std::cerr << "aie run: " << s.error << '\n';
    return exit_code(s.status);
  } catch (const aie::pipeline::RunError& e) {
    if (e.has_summary && !o.quiet) print_summary(e.summary, o.out_dir);
    std::cerr << "aie run: " << e.what() << '\n';
    return exit_code(e.status);
  } catch (const std::exception& e) {
    std::cerr << "aie run: " << e.what() << '\n';
    return exit_code(ExitStatus::error);
  }
}

}  // namespace

AIE_COMMAND(run, "run a mission over a dataset: enhancement chain + SLAM; TUM trajectory, map, metrics", run_run)
