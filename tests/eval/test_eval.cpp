#include "aie/eval/evaluate.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>
#include <sys/stat.h>

using namespace aie::eval;

namespace {

const std::string kFixtures = std::string(AIE_SOURCE_DIR) + "/tests/fixtures/trajectories/";
const std::string kEvoData = std::string(AIE_SHARED_DATA_DIR) + "/trajectories/evo_testdata/";

bool exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

// A smooth, non-planar ground truth at 30 Hz.
Trajectory make_groundtruth(int n) {
  Trajectory gt;
  for (int i = 0; i < n; ++i) {
    const double t = i / 30.0;
    StampedPose p;
    p.timestamp = 100.0 + t;
    p.t = Eigen::Vector3d(std::cos(0.5 * t) * 2.0, std::sin(0.7 * t) * 1.5, 0.3 * std::sin(1.3 * t));
    p.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.4 * t, Eigen::Vector3d(0.2, 0.3, 1.0).normalized()));
    gt.poses.push_back(p);
  }
  return gt;
}

// Applies x -> s R x + t to positions and R to orientations.
Trajectory transformed(const Trajectory& tr, double s, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Trajectory out = tr;
  for (auto& p : out.poses) {
    p.t = s * R * p.t + t;
    p.q = Eigen::Quaterniond(R * p.q.toRotationMatrix());
  }
  return out;
}

std::string error_of(const std::string& file) {
  try {
    read_trajectory(kFixtures + file);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(EvalStats, MatchNumpyDefinitions) {
  const ErrorStats s = error_stats({1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population std
  EXPECT_DOUBLE_EQ(s.min, 1);
  EXPECT_DOUBLE_EQ(s.max, 4);
}

TEST(Eval, RecoversAKnownSimilarityExactly) {
  const Trajectory gt = make_groundtruth(300);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  // The estimate lives in its own frame with its own scale (monocular SLAM).
  const Trajectory est = transformed(gt, 0.37, R, Eigen::Vector3d(3, -1, 2));
  EvalOptions o;
  const EvalResult r = evaluate(est, gt, o);
  EXPECT_EQ(r.matched, 300u);
  EXPECT_LT(r.ate.rms, 1e-9);
  EXPECT_NEAR(r.scale, 1 / 0.37, 1e-9);
  EXPECT_LT(r.rpe_rot.max, 1e-6);  // degrees
  EXPECT_NEAR(r.coverage, 1.0, 1e-12);
  // Without scale the error is large; without alignment larger still.
  o.align = Alignment::se3;
  const double se3 = evaluate(est, gt, o).ate.rms;
  o.align = Alignment::none;
  EXPECT_GT(se3, 0.3);
  EXPECT_GT(evaluate(est, gt, o).ate.rms, se3);
}

TEST(Eval, AteEqualsTheKnownNoiseAfterAlignment) {
  const Trajectory gt = make_groundtruth(600);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  Trajectory noisy = gt;
  double sq = 0;
  for (auto& p : noisy.poses) {
    const Eigen::Vector3d n(noise(rng), noise(rng), noise(rng));
    p.t += n;
    sq += n.squaredNorm();
  }
  const double noise_rms = std::sqrt(sq / noisy.size());
  // Without alignment the ATE is exactly the noise.
  EvalOptions o;
  o.align = Alignment::none;
  EXPECT_NEAR(evaluate(noisy, gt, o).ate.rms, noise_rms, 1e-12);
  // Hidden behind a similarity, Umeyama recovers it; the least-squares fit
  // absorbs a little of the noise (7 of 1800 degrees of freedom).
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-1.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Trajectory est = transformed(noisy, 2.5, R, Eigen::Vector3d(-4, 0.5, 9));
  o.align = Alignment::sim3;
  const EvalResult r = evaluate(est, gt, o);
  EXPECT_NEAR(r.ate.rms, noise_rms, 0.01 * noise_rms);
  EXPECT_NEAR(r.scale, 0.4, 0.004);
}

TEST(Eval, RpeMeasuresAKnownDrift) {
  const Trajectory gt = make_groundtruth(200);
  Trajectory est = gt;
  const Eigen::Vector3d drift(0.003, -0.004, 0.0);  // 5 mm per frame, in the world frame
  for (size_t i = 0; i < est.size(); ++i) est.poses[i].t += drift * static_cast<double>(i);
  EvalOptions o;
  o.align = Alignment::none;
  const EvalResult r = evaluate(est, gt, o);
  EXPECT_NEAR(r.rpe_trans.mean, 0.005, 1e-12);
  EXPECT_NEAR(r.rpe_trans.max, 0.005, 1e-12);
  EXPECT_EQ(r.rpe_trans.count, 199u);
  o.rpe_delta = 10;
  const EvalResult r10 = evaluate(est, gt, o);
  EXPECT_NEAR(r10.rpe_trans.mean, 0.05, 1e-12);
  EXPECT_EQ(r10.rpe_trans.count, 19u);
}

// A delta longer than the trajectory leaves no pair: an RPE of 0 would read
// as a perfect one, so evaluate refuses, saying the delta and the span.
TEST(Eval, RpeWithoutAPairIsAnError) {
  const Trajectory gt = make_groundtruth(30);  // 1 s, 29 frames apart
  EvalOptions o;
  o.align = Alignment::none;
  o.rpe_delta = 29;
  EXPECT_EQ(evaluate(gt, gt, o).rpe_trans.count, 1u);
  for (const DeltaUnit unit : {DeltaUnit::frames, DeltaUnit::seconds, DeltaUnit::meters}) {
    o.rpe_unit = unit;
    o.rpe_delta = 40;
    try {
      const EvalResult r = evaluate(gt, gt, o);
      ADD_FAILURE() << "an RPE over " << r.rpe_trans.count << " pairs was reported";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("no pose pair for the RPE: its delta 40"), std::string::npos) << e.what();
    }
  }
}

TEST(Eval, ScaleDriftMeasuresAShrinkingEstimate) {
  const Trajectory gt = make_groundtruth(600);
  // A similarity of the truth keeps its scale: no drift, however it is scaled.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.5, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
  EXPECT_NEAR(evaluate(transformed(gt, 0.2, R, Eigen::Vector3d(1, 2, 3)), gt, {}).scale_drift, 1.0, 1e-9);
  // Monocular scale collapse: every step of the estimate is the true step times
  // a factor that falls from 1 to 0.1 along the run.
  Trajectory est = gt;
  const double n = static_cast<double>(gt.size() - 1);
  for (size_t i = 1; i < gt.size(); ++i) {
    const double f = 1.0 - 0.9 * static_cast<double>(i) / n;
    est.poses[i].t = est.poses[i - 1].t + f * (gt.poses[i].t - gt.poses[i - 1].t);
  }
  const EvalResult r = evaluate(est, gt, {});
  // Thirds average the factor: about 0.85 for the first, 0.25 for the last.
  EXPECT_GT(r.scale_drift, 0.2);
  EXPECT_LT(r.scale_drift, 0.45);
  // Growing instead of shrinking reads above 1.
  Trajectory grow = gt;
  for (size_t i = 1; i < gt.size(); ++i) {
    const double f = 1.0 + 2.0 * static_cast<double>(i) / n;
    grow.poses[i].t = grow.poses[i - 1].t + f * (gt.poses[i].t - gt.poses[i - 1].t);
  }
  EXPECT_GT(evaluate(grow, gt, {}).scale_drift, 1.8);
  // Too few poses for thirds: unknown, and null in the JSON.
  Trajectory few;
  few.poses.assign(gt.poses.begin(), gt.poses.begin() + 5);
  const EvalResult rf = evaluate(few, gt, {});
  EXPECT_TRUE(std::isnan(rf.scale_drift));
  const auto unknown = nlohmann::json::parse(to_json(rf)), known = nlohmann::json::parse(to_json(r));
  ASSERT_TRUE(unknown.contains("scale_drift")) << unknown;
  EXPECT_TRUE(unknown["scale_drift"].is_null()) << unknown;
  EXPECT_NEAR(known.value("scale_drift", -1.0), r.scale_drift, 1e-6) << known;
}

TEST(Eval, RelativeMotionErrorIgnoresFrameAndScaleButNotDirection) {
  const Trajectory gt = make_groundtruth(100);
  const double t1 = gt.poses[10].timestamp, t2 = gt.poses[40].timestamp;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.2, Eigen::Vector3d(1, 0, 1).normalized()).toRotationMatrix();
  const MotionError same = relative_motion_error(transformed(gt, 0.05, R, Eigen::Vector3d(4, 4, 4)), gt, t1, t2);
  EXPECT_LT(same.rotation_deg, 1e-6);
  EXPECT_LT(same.direction_deg, 1e-5);
  // The second camera put on the other side of the first: the translation is
  // reversed (180 deg) and the rotation is untouched.
  Trajectory flipped = gt;
  StampedPose& p2 = flipped.poses[40];
  p2.t = gt.poses[10].t - (gt.poses[40].t - gt.poses[10].t);
  const MotionError f = relative_motion_error(flipped, gt, t1, t2);
  EXPECT_NEAR(f.direction_deg, 180.0, 1e-6);
  EXPECT_LT(f.rotation_deg, 1e-6);
  // A known extra rotation of the second camera is reported as it is.
  Trajectory turned = gt;
  turned.poses[40].q = Eigen::Quaterniond(gt.poses[40].q.toRotationMatrix() *
                                          Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix());
  EXPECT_NEAR(relative_motion_error(turned, gt, t1, t2).rotation_deg, 3.0, 1e-6);
  // No motion between the two times has no direction: refused, not 0 or NaN.
  EXPECT_THROW(relative_motion_error(gt, gt, t1, t1), std::invalid_argument);
  // A time without a pose is the caller's mistake, named.
  try {
    relative_motion_error(gt, gt, t1, 1e6);
    FAIL() << "no pose at t = 1e6";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no pose within"), std::string::npos) << e.what();
  }
}

TEST(Eval, AssociatesByTimestampAndReportsCoverage) {
  const Trajectory gt = make_groundtruth(300);
  Trajectory est;
  // Estimate only for the first half, at 10 Hz, stamped 4 ms late.
  for (size_t i = 0; i < 150; i += 3) {
    StampedPose p = gt.poses[i];
    p.timestamp += 0.004;
    est.poses.push_back(p);
  }
  EvalOptions o;
  o.max_dt = 0.01;
  EvalResult r = evaluate(est, gt, o);
  EXPECT_EQ(r.matched, 50u);
  EXPECT_LT(r.ate.rms, 1e-9);
  // 49 gaps of 0.1 s over a ground-truth span of 299 / 30 s.
  EXPECT_NEAR(r.coverage, 4.9 / (299.0 / 30.0), 1e-9);
  // A tracking loss: drop the estimate between 2 s and 4 s.
  Trajectory lost;
  for (const auto& p : est.poses)
    if (p.timestamp - 100.0 < 2.0 || p.timestamp - 100.0 > 4.0) lost.poses.push_back(p);
  const EvalResult rl = evaluate(lost, gt, o);
  EXPECT_NEAR(rl.coverage, r.coverage - 2.1 / (299.0 / 30.0), 0.011);
  o.max_dt = 0.001;
  EXPECT_THROW(evaluate(est, gt, o), std::invalid_argument);  // nothing matches
}

TEST(EvalIo, ReadsTumKittiAndEurocAndRoundTrips) {
  const Trajectory tum = read_trajectory(kFixtures + "small_tum.txt");
  ASSERT_EQ(tum.size(), 4u);
  EXPECT_DOUBLE_EQ(tum.poses[2].t.y(), 0.01);
  EXPECT_NEAR(tum.poses[3].q.z(), 0.0998334, 1e-6);
  const Trajectory kitti = read_kitti(kFixtures + "small_kitti.txt", kFixtures + "small_kitti_times.txt");
  ASSERT_EQ(kitti.size(), 3u);
  EXPECT_DOUBLE_EQ(kitti.poses[2].timestamp, 0.2);
  EXPECT_DOUBLE_EQ(kitti.poses[1].t.x(), 0.5);
  EXPECT_NEAR(Eigen::AngleAxisd(kitti.poses[2].q).angle(), 0.1, 1e-6);
  EXPECT_EQ(read_trajectory(kFixtures + "small_kitti.txt").size(), 3u);  // detected, 10 fps stamps
  const Trajectory euroc = read_trajectory(kFixtures + "small_euroc.csv");
  ASSERT_EQ(euroc.size(), 2u);
  EXPECT_NEAR(euroc.poses[1].timestamp - euroc.poses[0].timestamp, 0.05, 1e-6);
  EXPECT_NEAR(euroc.poses[1].q.w(), 0.7071068, 1e-6);

  const std::string out = std::string(AIE_BINARY_DIR) + "/test_eval_roundtrip.txt";
  write_tum(tum, out);
  const Trajectory back = read_tum(out);
  ASSERT_EQ(back.size(), tum.size());
  for (size_t i = 0; i < tum.size(); ++i) {
    EXPECT_NEAR(back.poses[i].timestamp, tum.poses[i].timestamp, 1e-6);
    EXPECT_LT((back.poses[i].t - tum.poses[i].t).norm(), 1e-8);
    EXPECT_LT(back.poses[i].q.angularDistance(tum.poses[i].q), 1e-7);
  }
  std::remove(out.c_str());
}

TEST(EvalIo, BadFilesNameThePathAndLine) {
  EXPECT_NE(error_of("bad_number.txt").find("bad_number.txt:3"), std::string::npos) << error_of("bad_number.txt");
  EXPECT_NE(error_of("bad_number.txt").find("'zero'"), std::string::npos);
  EXPECT_NE(error_of("bad_columns.txt").find("bad_columns.txt:2"), std::string::npos) << error_of("bad_columns.txt");
  EXPECT_NE(error_of("zero_quaternion.txt").find(":2: the quaternion is zero"), std::string::npos);
  EXPECT_NE(error_of("backwards_time.txt").find(":2: timestamp"), std::string::npos);
  EXPECT_NE(error_of("missing.txt").find("cannot be opened"), std::string::npos);
  EXPECT_THROW(parse_alignment("affine"), std::invalid_argument);
}

TEST(EvalPlot, WritesAReadablePng) {
  const Trajectory gt = make_groundtruth(100);
  const Trajectory est = transformed(gt, 2.0, Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 1, 1));
  const EvalResult r = evaluate(est, gt, EvalOptions{});
  const std::string png = std::string(AIE_BINARY_DIR) + "/test_eval_plot.png";
  plot_result(r, gt, png, "synthetic");
  const cv::Mat img = cv::imread(png);
  ASSERT_FALSE(img.empty());
  EXPECT_GE(img.cols, 1000);
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey < 128), 2000);  // axes, labels and curves were drawn
  std::remove(png.c_str());
}

// The per-pose CSV is what a user sorts to find the frames that carry the
// error: one row per matched pose, and its errors are the ATE's own.
TEST(EvalErrorsCsv, HoldsEveryMatchedPoseAndTheAteOfEach) {
  if (!exists(kEvoData + "freiburg1_xyz-groundtruth.txt")) GTEST_SKIP() << "shared data not found at " << kEvoData;
  const EvalResult r = evaluate(read_tum(kEvoData + "freiburg1_xyz-ORB_kf_mono.txt"),
                                read_tum(kEvoData + "freiburg1_xyz-groundtruth.txt"), EvalOptions{});
  const std::string csv = std::string(AIE_BINARY_DIR) + "/test_eval_errors.csv";
  write_errors_csv(r, csv);
  std::ifstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "time,gt_x,gt_y,gt_z,est_x,est_y,est_z,ate");
  size_t rows = 0;
  double sum_sq = 0, last_time = -1;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 8u) << line;
    EXPECT_GT(v[0], last_time);
    last_time = v[0];
    const double dist = std::sqrt((v[1] - v[4]) * (v[1] - v[4]) + (v[2] - v[5]) * (v[2] - v[5]) +
                                  (v[3] - v[6]) * (v[3] - v[6]));
    EXPECT_NEAR(dist, v[7], 1e-6);
    sum_sq += v[7] * v[7];
    ++rows;
  }
  EXPECT_EQ(rows, r.matched);
  EXPECT_NEAR(std::sqrt(sum_sq / rows), r.ate.rms, 1e-6);
  std::remove(csv.c_str());
  // A file that cannot be written is an error that names it, and leaves nothing behind.
  const std::string bad = std::string(AIE_BINARY_DIR) + "/no_such_dir/errors.csv";
  try {
    write_errors_csv(r, bad);
    ADD_FAILURE() << "no error for " << bad;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

// evo's stored results for KITTI 00 (res_files/*.zip, stats.json).
TEST(EvalEvo, Kitti00MatchesEvoApeAndRpe) {
  if (!exists(kEvoData + "KITTI_00_gt.txt")) GTEST_SKIP() << "shared data not found at " << kEvoData;
  const Trajectory gt = read_kitti(kEvoData + "KITTI_00_gt.txt");
  struct Case { const char* file; double ape_rmse, ape_mean, ape_median, ape_std, ape_max; double rpe_rmse, rpe_mean, rpe_max; };
  const Case cases[] = {
      {"KITTI_00_ORB.txt", 1.3034497145650266, 1.1569971285389768, 1.065624769555848, 0.6002822693968323,
       3.587949120678954, 0.22626134329310163, 0.16901737200653275, 1.2722090778658726},
      {"KITTI_00_SPTAM.txt", 3.738487907582613, 3.4909766330848684, 3.6425846417432637, 1.3376748418045645,
       7.7689774065713175, 0.27607109043606004, 0.22284797909537604, 1.2065944255781629}};
  for (const Case& c : cases) {
    const Trajectory est = read_kitti(kEvoData + c.file);
    EvalOptions o;
    o.align = Alignment::se3;  // evo_ape kitti ... -a
    o.rpe_delta = 10;          // evo_rpe kitti ... --delta 10 --delta_unit m
    o.rpe_unit = DeltaUnit::meters;
    const EvalResult r = evaluate(est, gt, o);
    EXPECT_EQ(r.matched, 4541u);
    EXPECT_NEAR(r.ate.rms, c.ape_rmse, 1e-6) << c.file;
    EXPECT_NEAR(r.ate.mean, c.ape_mean, 1e-6) << c.file;
    EXPECT_NEAR(r.ate.median, c.ape_median, 1e-6) << c.file;
    EXPECT_NEAR(r.ate.std, c.ape_std, 1e-6) << c.file;
    EXPECT_NEAR(r.ate.max, c.ape_max, 1e-6) << c.file;
    EXPECT_NEAR(r.rpe_trans.rms, c.rpe_rmse, 1e-6) << c.file;
    EXPECT_NEAR(r.rpe_trans.mean, c.rpe_mean, 1e-6) << c.file;
    EXPECT_NEAR(r.rpe_trans.max, c.rpe_max, 1e-6) << c.file;
  }
}

// No stored evo numbers for these: ORB-SLAM monocular keyframes are known to
// be accurate to about a centimetre on both sequences after Sim(3) alignment.
TEST(EvalEvo, TumOrbMonocularKeyframesAreCentimetreAccurate) {
  if (!exists(kEvoData + "freiburg1_xyz-groundtruth.txt")) GTEST_SKIP() << "shared data not found at " << kEvoData;
  const EvalResult fr1 = evaluate(read_tum(kEvoData + "freiburg1_xyz-ORB_kf_mono.txt"),
                                  read_tum(kEvoData + "freiburg1_xyz-groundtruth.txt"), EvalOptions{});
  EXPECT_EQ(fr1.matched, 32u);
  EXPECT_GT(fr1.ate.rms, 0.002);
  EXPECT_LT(fr1.ate.rms, 0.02);
  const EvalResult fr2 = evaluate(read_tum(kEvoData + "fr2_desk_ORB_kf_mono.txt"),
                                  read_tum(kEvoData + "fr2_desk_groundtruth.txt"), EvalOptions{});
  EXPECT_GT(fr2.matched, 100u);
  EXPECT_LT(fr2.ate.rms, 0.02);
  EXPECT_GT(fr2.scale, 1.0);  // monocular maps have arbitrary scale
}

// Drift and local error told apart: an estimate whose heading slowly bends
// away from the truth is right over any 5 s window aligned alone while its
// whole-run error grows; a noisy but unbent one is as wrong in its windows
// as over the run.
TEST(Eval, WindowedAteSeparatesDriftFromLocalError) {
  const Trajectory gt = make_groundtruth(600);  // 20 s at 30 Hz
  Trajectory bent = gt;
  for (size_t i = 1; i < gt.size(); ++i) {
    // Every step rotated a little more about z: the path curls away from the truth.
    const double angle = 0.015 * static_cast<double>(i) / 30.0;
    const Eigen::Vector3d step = gt.poses[i].t - gt.poses[i - 1].t;
    bent.poses[i].t = bent.poses[i - 1].t + Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()) * step;
  }
  const double whole = evaluate(bent, gt, {}).ate.rms;
  const WindowedError w = windowed_ate(bent, gt, 5.0, {});
  EXPECT_EQ(w.rms.size(), 4u);
  EXPECT_DOUBLE_EQ(w.starts.front(), gt.poses.front().timestamp);
  EXPECT_GT(whole, 5 * w.stats.max) << "whole " << whole << " worst window " << w.stats.max;

  Trajectory noisy = gt;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (auto& p : noisy.poses) p.t += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  const WindowedError wn = windowed_ate(noisy, gt, 5.0, {});
  EXPECT_NEAR(wn.stats.median, evaluate(noisy, gt, {}).ate.rms, 0.003);

  // Windows too short for min_poses are left out rather than reported as 0.
  Trajectory sparse;
  for (size_t i = 0; i < gt.size(); i += 60) sparse.poses.push_back(gt.poses[i]);  // one pose per 2 s
  EXPECT_TRUE(windowed_ate(sparse, gt, 5.0, {}).rms.empty());
  EXPECT_THROW(windowed_ate(gt, gt, 0.0, {}), std::invalid_argument);
}
