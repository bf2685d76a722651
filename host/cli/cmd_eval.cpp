// aie eval: ATE / RPE / coverage of an estimated trajectory against ground
// truth, with evo's definitions (TUM, KITTI or EuRoC CSV files).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include <boost/program_options.hpp>

#include "aie/eval/evaluate.hpp"
#include "command.hpp"

namespace {

namespace po = boost::program_options;

aie::eval::Trajectory load(const std::string& path, const std::string& format, const std::string& times) {
  if (format == "tum") return aie::eval::read_tum(path);
  if (format == "kitti") return aie::eval::read_kitti(path, times);
  if (format == "euroc") return aie::eval::read_euroc_csv(path);
  if (format == "auto") {
    if (!times.empty()) return aie::eval::read_kitti(path, times);
    return aie::eval::read_trajectory(path);
  }
  throw std::invalid_argument("unknown format '" + format + "' (known: auto, tum, kitti, euroc)");
}

int run_eval(int argc, char** argv) {
  std::string estimate, groundtruth, align, plot, errors, rpe_unit, est_format, gt_format, est_times, gt_times;
  aie::eval::EvalOptions o;
  po::options_description desc(
      "aie eval --estimate E --groundtruth G [--align sim3|se3|none] [--max-dt S] [--json] [--plot FILE.png] [--errors FILE.csv]\n\n"
      "Associates poses by timestamp, aligns the estimate with Umeyama (sim3: with scale, for\n"
      "monocular SLAM), and reports ATE (translation part), RPE and the fraction of the ground\n"
      "truth's time covered by the estimate, as evo / the TUM benchmark define them.\n\nOptions");
  desc.add_options()("help,h", "show this help")(
      "estimate,e", po::value<std::string>(&estimate), "estimated trajectory (TUM, KITTI or EuRoC CSV)")(
      "groundtruth,g", po::value<std::string>(&groundtruth), "ground-truth trajectory")(
      "align,a", po::value<std::string>(&align)->default_value("sim3"), "sim3 | se3 | none")(
      "max-dt", po::value<double>(&o.max_dt)->default_value(0.02, "0.02"), "largest timestamp difference of a pair, s")(
      "rpe-delta", po::value<double>(&o.rpe_delta)->default_value(1.0, "1"), "RPE pair distance")(
      "rpe-unit", po::value<std::string>(&rpe_unit)->default_value("frames"), "frames | m | s")(
      "coverage-gap", po::value<double>(&o.coverage_gap)->default_value(0.0, "0"),
      "longest gap between estimate poses still counted as covered, s (0: 5x median period)")(
      "est-format", po::value<std::string>(&est_format)->default_value("auto"), "auto | tum | kitti | euroc")(
      "gt-format", po::value<std::string>(&gt_format)->default_value("auto"), "auto | tum | kitti | euroc")(
      "est-times", po::value<std::string>(&est_times), "timestamps file for a KITTI estimate")(
      "gt-times", po::value<std::string>(&gt_times), "timestamps file for a KITTI ground truth")(
      "json", "print one JSON object instead of a table")(
      "plot", po::value<std::string>(&plot), "write top/side views and the error over time to a PNG")(
      "errors", po::value<std::string>(&errors),
      "write each matched pose's time, positions (ground truth, aligned estimate) and ATE to a CSV");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, desc), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "aie eval: " << e.what() << "\n(see aie eval --help)\n";
    return 2;
  }
  if (vm.count("help")) {
    std::cout << desc << '\n';
    return 0;
  }
  if (estimate.empty() || groundtruth.empty()) {
    std::cerr << "aie eval: --estimate and --groundtruth are required (see aie eval --help)\n";
    return 2;
  }
  try {
    o.align = aie::eval::parse_alignment(align);
    o.rpe_unit = aie::eval::parse_delta_unit(rpe_unit);
  } catch (const std::invalid_argument& e) {
    std::cerr << "aie eval: " << e.what() << '\n';
    return 2;
  }
  try {
    const aie::eval::Trajectory est = load(estimate, est_format, est_times);
    const aie::eval::Trajectory gt = load(groundtruth, gt_format, gt_times);
    const aie::eval::EvalResult r = aie::eval::evaluate(est, gt, o);
    if (!plot.empty()) aie::eval::plot_result(r, gt, plot, estimate);
    if (!errors.empty()) aie::eval::write_errors_csv(r, errors);
    if (vm.count("json")) {
      std::cout << aie::eval::to_json(r) << '\n';
    } else {
      std::printf("matched %zu of %zu estimate / %zu ground-truth poses, coverage %.1f%%, %s alignment, scale %.6g\n",
                  r.matched, r.estimate_poses, r.groundtruth_poses, 100 * r.coverage,
                  aie::eval::alignment_name(o.align), r.scale);
      if (std::isfinite(r.scale_drift))
        std::printf("scale drift %.3f (the last third's size over the first third's; 1: none)\n", r.scale_drift);
      std::printf("%-18s %10s %10s %10s %10s %10s %10s\n", "", "rms", "mean", "median", "std", "min", "max");
      const auto row = [](const char* name, const aie::eval::ErrorStats& s) {
        std::printf("%-18s %10.6f %10.6f %10.6f %10.6f %10.6f %10.6f\n", name, s.rms, s.mean, s.median, s.std, s.min,
                    s.max);
      };
      row("ATE [m]", r.ate);
      row("RPE trans [m]", r.rpe_trans);
      row("RPE rot [deg]", r.rpe_rot);
      if (!plot.empty()) std::printf("plot: %s\n", plot.c_str());
      if (!errors.empty()) std::printf("errors: %s\n", errors.c_str());
    }
  } catch (const std::invalid_argument& e) {
    std::cerr << "aie eval: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "aie eval: " << e.what() << '\n';
    return 1;
  }
  return 0;
}

}  // namespace

AIE_COMMAND(eval, "trajectory error (ATE, RPE, coverage) against ground truth, evo-compatible", run_eval)
