// Trajectory evaluation with the TUM benchmark / evo definitions: timestamp
// association, Umeyama alignment, absolute trajectory error (ATE, translation
// part) and relative pose error (RPE).
#pragma once

#include <Eigen/Geometry>

#include <string>
#include <vector>

#include "aie/eval/trajectory.hpp"

namespace aie::eval {

enum class Alignment { none, se3, sim3 };
Alignment parse_alignment(const std::string& name);  // "none" | "se3" | "sim3"; throws otherwise
const char* alignment_name(Alignment a);

enum class DeltaUnit { frames, meters, seconds };
DeltaUnit parse_delta_unit(const std::string& name);  // "frames" | "m" | "meters" | "s" | "seconds"

struct EvalOptions {
  Alignment align = Alignment::sim3;  // sim3 for monocular (unknown scale)
  double max_dt = 0.02;               // s, largest timestamp difference of a matched pair
  double rpe_delta = 1.0;             // pair distance for RPE
  DeltaUnit rpe_unit = DeltaUnit::frames;
  // Longest time between consecutive matched estimate poses that still counts
  // as covered (s); 0 = 5x the median estimate period (at least 2 max_dt).
  double coverage_gap = 0;
};

struct ErrorStats {
  double rms = 0, mean = 0, median = 0, std = 0, min = 0, max = 0;
  size_t count = 0;
};
ErrorStats error_stats(std::vector<double> values);

struct EvalResult {
  ErrorStats ate;        // m, translation part after alignment
  ErrorStats rpe_trans;  // m
  ErrorStats rpe_rot;    // degrees
  size_t matched = 0;    // associated pose pairs
  size_t estimate_poses = 0, groundtruth_poses = 0;
  // Fraction of the ground truth's time span covered by the estimate: the sum
  // of the gaps between consecutive matched estimate poses that are not longer
  // than coverage_gap, over the ground truth's span. Tracking losses lower it.
  double coverage = 0;
  double coverage_gap = 0;  // the gap limit used (s)
  double scale = 1;                                   // of the alignment
  // Monocular scale drift: the size of the estimate's last third against its
  // first third (each third of the matched poses aligned on its own with
  // Umeyama sim3): 1 when the scale holds, 0.1 when the map shrank tenfold.
  // NaN when a third has fewer than 3 poses or does not move.
  double scale_drift = 0;
  Eigen::Matrix4d alignment = Eigen::Matrix4d::Identity();  // applied to the estimate
  EvalOptions options;
  // Per matched pair (for plots): time, ground-truth and aligned estimate positions, error.
  std::vector<double> times;
  std::vector<Eigen::Vector3d> gt_positions, est_positions;
  std::vector<double> ate_errors;
};

// Throws std::invalid_argument when fewer than 3 poses match (2 for none/se3
// alignment is not enough either: Umeyama needs 3 non-collinear points).
EvalResult evaluate(const Trajectory& estimate, const Trajectory& groundtruth, const EvalOptions& options);

// The error over short windows, each aligned on its own: a run that is
// locally right but drifts has small window errors and a large whole-run ATE;
// one that is locally wrong has both large. Windows of `window_s` seconds of
// the estimate, back to back; a window with fewer than `min_poses` matched
// poses, or one whose estimate does not move, is left out.
struct WindowedError {
  double window_s = 0;
  std::vector<double> starts;  // s, first estimate time of each window kept
  std::vector<double> rms;     // m, ATE RMS of each window kept
  ErrorStats stats;            // over the windows' RMS values (count 0: no window)
};
WindowedError windowed_ate(const Trajectory& estimate, const Trajectory& groundtruth, double window_s,
                           const EvalOptions& options, size_t min_poses = 10);

// How far the estimate's motion between times t1 and t2 (e.g. the first two
// keyframes: the two-view initialisation) is from the ground truth's, free of
// the estimate's frame and scale: the angle of the relative rotation's error,
// and the angle between the two translation directions (in the first camera).
struct MotionError {
  double rotation_deg = 0, direction_deg = 0;
};
// Throws std::invalid_argument when a time has no pose within max_dt in either
// trajectory, or either trajectory does not move between them.
MotionError relative_motion_error(const Trajectory& estimate, const Trajectory& groundtruth, double t1, double t2,
                                  double max_dt = 0.02);

// One JSON object: ate_rms, ate_mean, ate_median, ate_std, ate_min, ate_max,
// rpe_trans_*, rpe_rot_*_deg, matched, estimate_poses, groundtruth_poses,
// coverage, coverage_gap, scale, scale_drift (null when NaN), align, max_dt, rpe_delta, rpe_unit.
std::string to_json(const EvalResult& result);

// Writes one CSV row per matched pose: time, the ground truth's position,
// the aligned estimate's and the ATE, so a user can find which frames carry
// the error (evo's --save_results gives the same per-pose data).
// Throws std::runtime_error naming the file if it cannot be written whole.
void write_errors_csv(const EvalResult& result, const std::string& csv_path);

// Draws top and side views of both trajectories and the error over time.
// Throws std::runtime_error if the file cannot be written.
void plot_result(const EvalResult& result, const Trajectory& groundtruth, const std::string& png_path,
                 const std::string& title = "");

}  // namespace aie::eval
