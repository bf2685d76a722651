#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "aie/camera/pinhole_camera.hpp"
#include "aie/metrics/metrics.hpp"
#include "aie/sim/capture.hpp"
#include "aie/sim/renderer.hpp"
#include "aie/sim/simulate.hpp"
#include "aie/sim/trajectory.hpp"
#include "aie/sim/water.hpp"

namespace fs = boost::filesystem;
using namespace aie::sim;

namespace {

// One scene for the whole test binary: building it takes about a second.
const Scene& shared_scene() {
  static const Scene scene(SceneOptions{}, 42);
  return scene;
}

std::vector<TimedPose> loop_poses(int frames) {
  TrajectoryOptions t;
  t.frames = frames;
  return make_trajectory(t, SceneOptions{}, 42);
}

// The paper's "average brightness": 4 * mean luma / 255 (as host/metrics).
double average_brightness(const cv::Mat& bgr) {
  const cv::Scalar m = cv::mean(bgr);
  return 4.0 * (0.114 * m[0] + 0.587 * m[1] + 0.299 * m[2]) / 255.0;
}

double bilinear(const cv::Mat& f, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  const double a = u - u0, b = v - v0;
  return (1 - a) * (1 - b) * f.at<float>(v0, u0) + a * (1 - b) * f.at<float>(v0, u0 + 1) +
         (1 - a) * b * f.at<float>(v0 + 1, u0) + a * b * f.at<float>(v0 + 1, u0 + 1);
}

fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::path(AIE_BINARY_DIR) / "test_tmp" / name;
  fs::remove_all(p);
  return p;
}

std::vector<std::string> data_lines(const fs::path& p) {
  std::ifstream f(p.string());
  std::vector<std::string> lines;
  for (std::string line; std::getline(f, line);)
    if (!line.empty() && line[0] != '#') lines.push_back(line);
  return lines;
}

// Known floor points, projected with the ground-truth pose, must land where
// the renderer saw that surface at that distance (pose and camera conventions,
// distortion and intersection all agree).
void check_projection_consistency(bool distortion) {
  const auto cam = aie::camera::paper_camera(distortion);
  const Renderer renderer(shared_scene(), cam);
  const auto poses = loop_poses(200);
  int checked = 0, agreed = 0;
  double worst_agreeing = 0;
  for (int k : {0, 70, 140}) {
    const Eigen::Isometry3d& T_wc = poses[k].T_wc;
    RenderOutput out;
    renderer.render_geometry(T_wc, out);
    const Eigen::Isometry3d T_cw = T_wc.inverse();
    for (double x = 0.3; x < 2.7; x += 0.037)
      for (double y = 0.3; y < 1.7; y += 0.041) {
        const Eigen::Vector3d X(x, y, shared_scene().height(x, y));
        const Eigen::Vector3d Xc = T_cw * X;
        if (Xc.z() < 0.05) continue;
        const Eigen::Vector2d px = cam.project(Xc);
        if (px.x() < 2 || px.y() < 2 || px.x() > cam.width - 3 || px.y() > cam.height - 3) continue;
        // Skip occlusion edges: the 2x2 neighbourhood must be one smooth surface.
        const int u0 = static_cast<int>(px.x()), v0 = static_cast<int>(px.y());
        cv::Mat patch = out.range(cv::Rect(u0, v0, 2, 2));
        double lo, hi;
        cv::minMaxLoc(patch, &lo, &hi);
        if (hi - lo > 0.01) continue;
        ++checked;
        const double rendered = bilinear(out.range, px.x(), px.y());
        const double err = std::abs(rendered - Xc.norm());
        if (err < 2e-3) {
          ++agreed;
          worst_agreeing = std::max(worst_agreeing, err);
        }
      }
  }
  ASSERT_GT(checked, 500);
  // Occluded points (behind coral) are the only allowed disagreements.
  EXPECT_GT(static_cast<double>(agreed) / checked, 0.97) << agreed << " of " << checked;
}

}  // namespace

TEST(SimScene, SurfaceIsPlausiblePool) {
  const Scene& s = shared_scene();
  EXPECT_GT(s.max_height(), 0.04);  // coral relief exists
  EXPECT_LT(s.max_height(), 0.3);
  EXPECT_LT(s.max_slope(), 3.0);
  EXPECT_NEAR(s.height(0.01, 0.01), 0.0, 0.005);  // flat at the walls
  EXPECT_EQ(s.floor_texture().levels.size() > 5, true);
}

TEST(SimRenderer, GroundTruthProjectsOntoRenderedSurface) { check_projection_consistency(false); }

TEST(SimRenderer, GroundTruthProjectsOntoRenderedSurfaceWithDistortion) {
  check_projection_consistency(true);
}

TEST(SimRenderer, RayHitsLieOnTheSurface) {
  const auto cam = aie::camera::paper_camera(false);
  const Renderer renderer(shared_scene(), cam);
  const Eigen::Isometry3d T_wc = loop_poses(1)[0].T_wc;
  RenderOutput out;
  renderer.render_geometry(T_wc, out);
  int floor_pixels = 0;
  double worst = 0;
  for (int v = 0; v < cam.height; v += 7)
    for (int u = 0; u < cam.width; u += 7) {
      if (out.surface_id.at<uchar>(v, u) != 1) continue;
      ++floor_pixels;
      const Eigen::Vector3d d = (T_wc.linear() * cam.unproject({u, v})).normalized();
      const Eigen::Vector3d X = T_wc.translation() + d * out.range.at<float>(v, u);
      worst = std::max(worst, std::abs(X.z() - shared_scene().height(X.x(), X.y())));
      // No earlier crossing: sample the ray densely before the hit.
      for (double s = 0.02; s < out.range.at<float>(v, u) - 0.01; s += 0.005) {
        const Eigen::Vector3d P = T_wc.translation() + d * s;
        ASSERT_GT(P.z(), shared_scene().height(P.x(), P.y())) << "ray passed through the floor at pixel " << u << "," << v;
      }
    }
  EXPECT_GT(floor_pixels, 2000);
  EXPECT_LT(worst, 1e-4);
}

TEST(SimRenderer, FeaturesMatchedAcrossFramesObeyGroundTruthEpipolarGeometry) {
  const auto cam = aie::camera::paper_camera(false);
  const Renderer renderer(shared_scene(), cam);
  const auto poses = loop_poses(20);
  RenderOutput a, b;
  const WaterParams w = preset("normal").to_params();
  renderer.render(poses[0].T_wc, w, 1, a);
  renderer.render(poses[12].T_wc, w, 2, b);  // 0.6 s apart, ~12 cm of motion
  cv::Mat ga, gb;
  cv::cvtColor(a.image, ga, cv::COLOR_BGR2GRAY);
  cv::cvtColor(b.image, gb, cv::COLOR_BGR2GRAY);
  auto orb = cv::ORB::create(1500);
  std::vector<cv::KeyPoint> ka, kb;
  cv::Mat da, db;
  orb->detectAndCompute(ga, cv::noArray(), ka, da);
  orb->detectAndCompute(gb, cv::noArray(), kb, db);
  ASSERT_GT(ka.size(), 800u) << "the texture should be rich in ORB features";
  // Lowe's ratio test keeps distinctive matches only.
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(da, db, knn, 2);
  std::vector<cv::DMatch> matches;
  for (const auto& k : knn)
    if (k.size() == 2 && k[0].distance < 0.75 * k[1].distance) matches.push_back(k[0]);
  ASSERT_GT(matches.size(), 150u);
  // Essential matrix of the ground-truth relative pose (camera a -> camera b).
  const Eigen::Isometry3d T_ba = poses[12].T_wc.inverse() * poses[0].T_wc;
  const Eigen::Vector3d t = T_ba.translation();
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d E = tx * T_ba.linear();
  const Eigen::Matrix3d Kinv = cam.K().inverse();
  const Eigen::Matrix3d F = Kinv.transpose() * E * Kinv;
  int consistent = 0;
  for (const auto& m : matches) {
    const Eigen::Vector3d x1(ka[m.queryIdx].pt.x, ka[m.queryIdx].pt.y, 1);
    const Eigen::Vector3d x2(kb[m.trainIdx].pt.x, kb[m.trainIdx].pt.y, 1);
    const Eigen::Vector3d l2 = F * x1;
    const double dist = std::abs(x2.dot(l2)) / std::hypot(l2.x(), l2.y());
    if (dist < 1.5) ++consistent;
  }
  EXPECT_GT(static_cast<double>(consistent) / matches.size(), 0.8)
      << consistent << " of " << matches.size() << " matches on their ground-truth epipolar line";
}

TEST(SimRenderer, DeterministicForASeed) {
  const auto cam = aie::camera::paper_camera(false);
  const Renderer renderer(shared_scene(), cam);
  const Eigen::Isometry3d T = loop_poses(1)[0].T_wc;
  const WaterParams w = preset("turbid_B").to_params();
  RenderOutput a, b, c;
  renderer.render(T, w, 7, a);
  renderer.render(T, w, 7, b);
  renderer.render(T, w, 8, c);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.image, c.image, cv::NORM_L1), 0.0);  // noise and snow follow the seed

  const Scene other(SceneOptions{}, 42);  // same seed, same scene
  const Renderer renderer2(other, cam);
  renderer2.render(T, w, 7, c);
  EXPECT_EQ(cv::norm(a.image, c.image, cv::NORM_INF), 0.0);
}

TEST(SimWater, PresetsSpanThePapersBrightnessAndTurbidity) {
  const auto cam = aie::camera::paper_camera(false);
  const Renderer renderer(shared_scene(), cam);
  const auto poses = loop_poses(400);
  std::map<std::string, double> brightness, contrast;
  for (const char* name : {"normal", "lowlight_A", "lowlight_B", "lowlight_C", "turbid_A", "turbid_B",
                                  "turbid_C", "lowlight_turbid"}) {
    double b = 0, s = 0;
    for (int k : {0, 130, 260}) {
      RenderOutput out;
      renderer.render(poses[k].T_wc, preset(name).to_params(), k, out);
      b += average_brightness(out.image) / 3;
      cv::Mat gray;
      cv::cvtColor(out.image, gray, cv::COLOR_BGR2GRAY);
      cv::Scalar mean, sd;
      cv::meanStdDev(gray, mean, sd);
      s += sd[0] / 3;  // global contrast
    }
    brightness[name] = b;
    contrast[name] = s;
  }
  // Paper, section 5: normal 2.0026, low light A 1.1119, B 0.4077, C 0.1966.
  EXPECT_NEAR(brightness["normal"], 2.0, 0.35);
  EXPECT_NEAR(brightness["lowlight_A"], 1.11, 0.25);
  EXPECT_NEAR(brightness["lowlight_B"], 0.41, 0.12);
  EXPECT_NEAR(brightness["lowlight_C"], 0.20, 0.08);
  EXPECT_LT(brightness["lowlight_turbid"], brightness["turbid_A"] * 0.7);
  // Turbidity: contrast falls A > B > C, all below normal.
  EXPECT_GT(contrast["normal"], contrast["turbid_A"] * 1.2);
  EXPECT_GT(contrast["turbid_A"], contrast["turbid_B"] * 1.2);
  EXPECT_GT(contrast["turbid_B"], contrast["turbid_C"] * 1.2);
}

TEST(SimWater, RedIsAttenuatedMost) {
  const WaterParams w = preset("normal").to_params();
  EXPECT_GT(w.absorption[2], w.absorption[1]);
  EXPECT_GT(w.absorption[2], w.absorption[0]);
  EXPECT_THROW(preset("murky"), std::invalid_argument);
}

TEST(SimWater, LabelsFollowThePresetsAndTheDynamicRunCoversAllClasses) {
  EXPECT_EQ(preset("normal").label(), ConditionClass::normal);
  for (const char* n : {"lowlight_A", "lowlight_B", "lowlight_C"})
    EXPECT_EQ(preset(n).label(), ConditionClass::lowlight) << n;
  for (const char* n : {"turbid_A", "turbid_B", "turbid_C"}) EXPECT_EQ(preset(n).label(), ConditionClass::turbid) << n;
  EXPECT_EQ(preset("lowlight_turbid").label(), ConditionClass::lowlight_turbid);
  std::map<ConditionClass, int> seen;
  double largest_step = 0;
  Condition previous = dynamic_condition(0);
  for (int i = 0; i <= 1000; ++i) {
    const Condition c = dynamic_condition(i / 1000.0);
    seen[c.label()]++;
    largest_step = std::max({largest_step, std::abs(c.darkness - previous.darkness),
                             std::abs(c.turbidity - previous.turbidity)});
    previous = c;
  }
  EXPECT_EQ(seen.size(), 4u);
  EXPECT_LT(largest_step, 0.01);  // smooth: no jumps between frames
}

TEST(SimTrajectory, SmoothRovMotionOverThePool) {
  for (const std::string& shape : trajectory_shapes()) {
    TrajectoryOptions o;
    o.shape = shape;
    o.frames = 800;
    const auto poses = make_trajectory(o, SceneOptions{}, 3);
    ASSERT_EQ(poses.size(), 800u);
    double min_speed = 1e9, max_speed = 0, max_rate = 0;
    for (size_t i = 0; i < poses.size(); ++i) {
      const Eigen::Vector3d p = poses[i].T_wc.translation();
      EXPECT_GT(p.x(), 0.3) << shape;
      EXPECT_LT(p.x(), 2.7) << shape;
      EXPECT_GT(p.y(), 0.3) << shape;
      EXPECT_LT(p.y(), 1.7) << shape;
      EXPECT_GT(p.z() - shared_scene().height(p.x(), p.y()), 0.4) << shape;
      EXPECT_NEAR(poses[i].T_wc.linear().determinant(), 1.0, 1e-9);
      if (i == 0) continue;
      const double dt = poses[i].timestamp - poses[i - 1].timestamp;
      const double v = (p - poses[i - 1].T_wc.translation()).norm() / dt;
      const double w = Eigen::AngleAxisd(poses[i - 1].T_wc.linear().transpose() * poses[i].T_wc.linear()).angle() / dt;
      min_speed = std::min(min_speed, v);
      max_speed = std::max(max_speed, v);
      max_rate = std::max(max_rate, w);
    }
    EXPECT_GT(min_speed, 0.1) << shape;
    EXPECT_LT(max_speed, 0.35) << shape;
    EXPECT_LT(max_rate, 1.2) << shape << " (rad/s)";
  }
  TrajectoryOptions bad;
  bad.shape = "spiral";
  EXPECT_THROW(make_trajectory(bad, SceneOptions{}, 1), std::invalid_argument);
}

TEST(SimSequence, WritesATumFolderWithGroundTruthLabelsAndCamera) {
  const fs::path dir = temp_dir("sim_sequence");
  SimulateOptions o;
  o.out_dir = dir.string();
  o.condition = "dynamic";
  o.trajectory.frames = 6;
  o.scale = 0.25;
  o.seed = 5;
  o.write_depth = true;
  simulate_sequence(o);
  const auto rgb = data_lines(dir / "rgb.txt");
  const auto gt = data_lines(dir / "groundtruth.txt");
  const auto labels = data_lines(dir / "labels.txt");
  ASSERT_EQ(rgb.size(), 6u);
  ASSERT_EQ(gt.size(), 6u);
  ASSERT_EQ(labels.size(), 6u);
  EXPECT_EQ(data_lines(dir / "depth.txt").size(), 6u);
  std::istringstream first(gt[1]);
  double ts, tx, ty, tz, qx, qy, qz, qw;
  ASSERT_TRUE(first >> ts >> tx >> ty >> tz >> qx >> qy >> qz >> qw);
  EXPECT_NEAR(ts, 0.05, 1e-9);
  EXPECT_NEAR(qx * qx + qy * qy + qz * qz + qw * qw, 1.0, 1e-6);
  const cv::Mat img = cv::imread((dir / "rgb" / "000003.png").string());
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 160);
  EXPECT_EQ(img.rows, 120);
  const auto cam = aie::camera::load_camera_yaml((dir / "camera.yaml").string());
  EXPECT_EQ(cam.width, 160);
  EXPECT_NEAR(cam.fx, 615.370616 * 0.25, 1e-6);
  EXPECT_NEAR(cam.fps, 20.0, 1e-9);
  std::ifstream meta((dir / "meta.json").string());
  const auto json = nlohmann::json::parse(meta);
  EXPECT_EQ(json.value("seed", -1), 5) << json;
  EXPECT_EQ(json.value("condition", ""), "dynamic") << json;
  EXPECT_NE(labels[0].find("rgb/000000.png normal"), std::string::npos);

  // Same seed, same output.
  const fs::path dir2 = temp_dir("sim_sequence_again");
  o.out_dir = dir2.string();
  simulate_sequence(o);
  const cv::Mat again = cv::imread((dir2 / "rgb" / "000003.png").string());
  EXPECT_EQ(cv::norm(img, again, cv::NORM_INF), 0.0);
  EXPECT_EQ(data_lines(dir2 / "groundtruth.txt"), gt);
}

// A camera that denoises before its codec: the factor scales the noise's
// standard deviation, measured as each frame's difference from the noiseless
// render of the same pose and seed.
TEST(SimSequence, TheSensorNoiseFactorScalesTheNoise) {
  const auto render = [](double factor, const std::string& name) {
    SimulateOptions o;
    o.out_dir = temp_dir(name).string();
    o.condition = "lowlight_B";
    o.trajectory.frames = 2;
    o.scale = 0.5;
    o.seed = 7;
    o.sensor_noise = factor;
    simulate_sequence(o);
    cv::Mat img = cv::imread((fs::path(o.out_dir) / "rgb" / "000001.png").string(), cv::IMREAD_GRAYSCALE);
    img.convertTo(img, CV_32F);
    return img;
  };
  const cv::Mat clean = render(0.0, "sim_noise_0");
  ASSERT_FALSE(clean.empty());
  const auto noise_sd = [&](const cv::Mat& img) {
    cv::Scalar mean, sd;
    cv::meanStdDev(img - clean, mean, sd);
    return sd[0];
  };
  const double raw = noise_sd(render(1.0, "sim_noise_1"));
  const double denoised = noise_sd(render(0.3, "sim_noise_03"));
  EXPECT_GT(raw, 2.0) << "lowlight_B's raw sensor is noisy";
  EXPECT_GT(denoised, 0.2 * raw);
  EXPECT_LT(denoised, 0.45 * raw);
  SimulateOptions bad;
  bad.out_dir = temp_dir("sim_noise_bad").string();
  bad.sensor_noise = -1;
  EXPECT_THROW(simulate_sequence(bad), std::invalid_argument);
}

TEST(SimSequence, RejectsBadOptionsClearly) {
  SimulateOptions o;
  o.out_dir = temp_dir("sim_bad").string();
  o.condition = "foggy";
  try {
    simulate_sequence(o);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("foggy"), std::string::npos);
  }
  o.condition = "normal";
  o.trajectory.shape = "zigzag";
  EXPECT_THROW(simulate_sequence(o), std::invalid_argument);
}

TEST(SimClassifierSet, WritesLabelledClassFolders) {
  const fs::path dir = temp_dir("sim_classifier");
  SimulateOptions o;
  o.out_dir = dir.string();
  o.scale = 0.2;
  simulate_classifier_set(o, 3);
  for (const char* cls : {"normal", "lowlight", "turbid", "lowlight_turbid"}) {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir / cls))
      if (e.path().extension() == ".png") ++n;
    EXPECT_EQ(n, 3) << cls;
  }
  const auto index = data_lines(dir / "index.csv");
  ASSERT_EQ(index.size(), 13u);  // header + 12
  // Low-light images are darker than normal ones.
  double dark = 0, light = 0;
  for (int i = 0; i < 3; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    dark += average_brightness(cv::imread((dir / "lowlight" / name).string()));
    light += average_brightness(cv::imread((dir / "normal" / name).string()));
  }
  EXPECT_LT(dark, light * 0.7);
}

TEST(SimScene, DrapesAPhotoAndNamesAMissingOne) {
  SceneOptions o;
  o.texture_image = std::string(AIE_SOURCE_DIR) + "/tests/fixtures/datasets/tum_small/rgb/000000.png";
  const Scene photo(o, 42);
  const auto cam = aie::camera::paper_camera(false);
  RenderOutput a, b;
  const Eigen::Isometry3d T = loop_poses(1)[0].T_wc;
  Renderer(photo, cam).render(T, preset("normal").to_params(), 1, a);
  Renderer(shared_scene(), cam).render(T, preset("normal").to_params(), 1, b);
  EXPECT_GT(cv::norm(a.image, b.image, cv::NORM_L1) / a.image.total(), 5.0);
  o.texture_image = "/no/such/seabed.jpg";
  try {
    Scene missing(o, 1);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/seabed.jpg"), std::string::npos);
  }
}

namespace {

// A real underwater photograph where the shared data has one, else a fixture frame.
cv::Mat a_photo() {
  cv::Mat p = cv::imread(std::string(AIE_SHARED_DATA_DIR) + "/underwater/EUVP_test/GTr_A/1.jpg", cv::IMREAD_COLOR);
  if (p.empty()) p = cv::imread(std::string(AIE_SOURCE_DIR) + "/tests/fixtures/datasets/tum_small/rgb/000000.png");
  return p;
}

}  // namespace

// The neutral variation is the presets' capture: the wide classifier sets
// vary only what the presets fix, never the water itself.
TEST(SimCapture, TheNeutralVariationIsThePresetsCapture) {
  const Condition c = preset("lowlight_turbid");
  const WaterParams a = c.to_params(), b = vary_water(c, CaptureVariation{});
  EXPECT_NEAR(a.ambient_level, b.ambient_level, 1e-12);
  EXPECT_EQ(a.lamp_power, b.lamp_power);
  EXPECT_EQ(a.noise_read, b.noise_read);
  EXPECT_EQ(a.scattering, b.scattering);
  const cv::Mat photo = a_photo();
  cv::Mat same = photo.clone();
  apply_capture(same, CaptureVariation{});
  EXPECT_EQ(cv::norm(same, photo, cv::NORM_INF), 0.0);
  // A draw is reproducible and inside its documented ranges.
  const CaptureVariation v = draw_capture_variation(7), w = draw_capture_variation(7);
  EXPECT_EQ(v.exposure, w.exposure);
  EXPECT_GE(v.daylight_falloff, 2.0);
  EXPECT_LE(v.daylight_falloff, 3.5);
  EXPECT_LE(v.vignetting, 0.4);
}

// A photograph seen through the water model obeys the class definitions:
// darkness dims it, turbidity veils it (lower contrast), and deeper rows
// lose red first; the same seed gives the same frame.
TEST(SimCapture, APhotoInWaterIsDarkenedAndVeiledAsTheClassesSay) {
  const cv::Mat photo = a_photo();
  ASSERT_FALSE(photo.empty());
  const CaptureVariation v;
  Condition clear, dark, murky;
  dark.darkness = 0.8;
  murky.turbidity = 0.8;
  const cv::Mat c = photo_in_water(photo, clear, v, 0.8, 2.0, 1);
  const cv::Mat d = photo_in_water(photo, dark, v, 0.8, 2.0, 1);
  const cv::Mat m = photo_in_water(photo, murky, v, 0.8, 2.0, 1);
  EXPECT_EQ(c.size(), cv::Size(640, 480));
  EXPECT_LT(average_brightness(d), 0.5 * average_brightness(c));
  EXPECT_LT(aie::metrics::rms_contrast(m), 0.6 * aie::metrics::rms_contrast(c));
  // Far rows (top) keep less red against blue than near rows (bottom).
  const cv::Scalar top = cv::mean(c.rowRange(0, 60)), bottom = cv::mean(c.rowRange(420, 480));
  EXPECT_LT(top[2] / top[0], bottom[2] / bottom[0]);
  EXPECT_EQ(cv::norm(c, photo_in_water(photo, clear, v, 0.8, 2.0, 1), cv::NORM_INF), 0.0);
  EXPECT_THROW(photo_in_water(photo, clear, v, 0.0, 2.0, 1), std::invalid_argument);
  EXPECT_THROW(photo_in_water(cv::Mat(), clear, v, 0.5, 2.0, 1), std::invalid_argument);
}

// No photograph is in both training and validation, and each photograph
// gives every class.
TEST(SimPhotoSet, SplitsByPhotographBeforeRendering) {
  const fs::path dir = temp_dir("sim_photo_set");
  std::vector<std::string> photos;
  for (int i = 0; i < 4; ++i)
    photos.push_back(std::string(AIE_SOURCE_DIR) + "/tests/fixtures/datasets/tum_small/rgb/00000" +
                     std::to_string(i) + ".png");
  SimulateOptions o;
  o.out_dir = dir.string();
  simulate_photo_set(o, photos, 1, 0.5);
  std::map<std::string, std::set<std::string>> splits_of;  // photo -> splits
  std::map<std::string, int> per_split;
  const auto lines = data_lines(dir / "index.csv");
  ASSERT_EQ(lines.size(), 17u);  // header + 4 photos x 4 classes
  for (size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string> cells;
    std::stringstream s(lines[i]);
    for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
    ASSERT_GE(cells.size(), 4u);
    splits_of[cells[3]].insert(cells[1]);
    ++per_split[cells[1]];
    EXPECT_TRUE(fs::is_regular_file(dir / cells[0])) << cells[0];
  }
  for (const auto& [photo, splits] : splits_of) EXPECT_EQ(splits.size(), 1u) << photo;
  EXPECT_EQ(per_split["val"], 8);  // 2 of the 4 photographs, 4 classes each
  EXPECT_EQ(per_split["train"], 8);
  EXPECT_THROW(simulate_photo_set(o, {"/no/such/photo.png"}, 1, 0.25), std::runtime_error);
  EXPECT_THROW(simulate_photo_set(o, photos, 1, 1.0), std::invalid_argument);
}

// The wide set keeps the plain set's poses and classes but sees them through
// other lamps and cameras: the frames differ, the classes still hold (dark
// frames darker), and meta.json says which set it is.
TEST(SimClassifierSet, AWideSetVariesTheCaptureButKeepsTheClasses) {
  const fs::path plain = temp_dir("sim_classifier_plain"), wide = temp_dir("sim_classifier_wide");
  SimulateOptions o;
  o.scale = 0.2;
  o.out_dir = plain.string();
  simulate_classifier_set(o, 3);
  o.out_dir = wide.string();
  o.wide_variation = true;
  simulate_classifier_set(o, 3);
  std::ifstream meta((wide / "meta.json").string());
  const auto m = nlohmann::json::parse(meta);
  EXPECT_EQ(m.value("classifier_set", nlohmann::json::object()).value("wide_variation", nlohmann::json()), true) << m;
  double changed = 0, dark = 0, light = 0;
  for (int i = 0; i < 3; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    const cv::Mat a = cv::imread((plain / "normal" / name).string()), b = cv::imread((wide / "normal" / name).string());
    changed += cv::norm(a, b, cv::NORM_L1) / a.total();
    dark += average_brightness(cv::imread((wide / "lowlight" / name).string()));
    light += average_brightness(b);
  }
  EXPECT_GT(changed / 3, 1.0);  // mean absolute change per pixel (sum of 3 channels, 8-bit)
  EXPECT_LT(dark, light * 0.7);
}

// The camera path balances a blue-green frame in linear light: full grey-world
// strength makes the channel means equal and keeps the luminance, strength
// above 1 turns it red-dominant, and a pedestal lifts black evenly.
TEST(SimCapture, TheCameraPathWhiteBalancesAndLiftsBlack) {
  cv::Mat frame(48, 64, CV_8UC3);
  cv::RNG rng(3);
  rng.fill(frame, cv::RNG::UNIFORM, cv::Scalar(90, 80, 40), cv::Scalar(130, 120, 70));  // BGR: blue-green water
  const auto linear_means = [](const cv::Mat& bgr) {
    cv::Mat f;
    bgr.convertTo(f, CV_32FC3, 1.0 / 255);
    cv::pow(f, 2.2, f);
    return cv::mean(f);
  };
  const auto luminance = [](const cv::Scalar& m) { return 0.0722 * m[0] + 0.7152 * m[1] + 0.2126 * m[2]; };
  CaptureVariation v;
  v.white_balance = 1.0;
  cv::Mat balanced = frame.clone();
  apply_capture(balanced, v);
  const cv::Scalar before = linear_means(frame), after = linear_means(balanced);
  EXPECT_GT(before[0], 2.5 * before[2]);  // blue far above red at first
  EXPECT_NEAR(after[2] / after[0], 1.0, 0.1);  // red as strong as blue after
  EXPECT_NEAR(after[1] / after[0], 1.0, 0.1);
  EXPECT_NEAR(luminance(after) / luminance(before), 1.0, 0.05);
  v.white_balance = 1.4;
  cv::Mat over = frame.clone();
  apply_capture(over, v);
  const cv::Scalar red = cv::mean(over);
  EXPECT_GT(red[2], red[1]);
  EXPECT_GT(red[2], red[0]);

  CaptureVariation pedestal;
  pedestal.black_level = 0.075;
  cv::Mat black(48, 64, CV_8UC3, cv::Scalar::all(0));
  apply_capture(black, pedestal);
  EXPECT_NEAR(cv::mean(black)[0], 0.075 * 255, 1.0);
  EXPECT_NEAR(cv::mean(black)[2], 0.075 * 255, 1.0);
}

// draw_camera_path leaves the other factors as drawn (the sets without it
// stay reproducible) and keeps inside its documented ranges.
TEST(SimCapture, TheCameraPathDrawKeepsTheOtherFactors) {
  int balanced = 0, lifted = 0, offset = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const CaptureVariation plain = draw_capture_variation(seed);
    CaptureVariation v = plain;
    draw_camera_path(seed * 7919, v);
    EXPECT_EQ(v.exposure, plain.exposure);
    EXPECT_EQ(v.lamp_gain, plain.lamp_gain);
    EXPECT_EQ(v.lens_blur_px, plain.lens_blur_px);
    EXPECT_EQ(v.jpeg_quality, plain.jpeg_quality);
    EXPECT_LE(v.white_balance, 1.4);
    EXPECT_LE(v.black_level, 0.075);
    for (double g : v.wb_gain) {
      EXPECT_GE(g, 0.8);
      EXPECT_LE(g, 1.25);
    }
    EXPECT_TRUE(v.dark_offset == 0.0 || (v.dark_offset >= 0.004 && v.dark_offset <= 0.02)) << v.dark_offset;
    balanced += v.white_balance > 0;
    lifted += v.black_level > 0;
    offset += v.dark_offset > 0;
  }
  EXPECT_GT(balanced, 70);  // about half of 200 each
  EXPECT_LT(balanced, 130);
  EXPECT_GT(lifted, 70);
  EXPECT_LT(lifted, 130);
  EXPECT_GT(offset, 95);  // about 60% of 200
  EXPECT_LT(offset, 145);
}

// Without the flat pedestal a draw is the same draw with no black level: the
// white balance and the sensor offset are kept, so a set rendered both ways
// differs only in the pedestal.
TEST(SimCapture, TheCameraPathWithoutTheFlatPedestalKeepsTheRestOfItsDraw) {
  int offset = 0;
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    CaptureVariation with = draw_capture_variation(seed), without = with;
    draw_camera_path(seed * 7919, with);
    draw_camera_path(seed * 7919, without, false);
    EXPECT_EQ(without.black_level, 0.0);
    EXPECT_EQ(without.white_balance, with.white_balance);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(without.wb_gain[c], with.wb_gain[c]);
    EXPECT_EQ(without.dark_offset, with.dark_offset);
    offset += without.dark_offset > 0;
  }
  EXPECT_GT(offset, 40);  // about 60 of 100: the offset stays on
  // A daylit frame then keeps its black: only the dim frame's gain lifts it.
  CaptureVariation v;
  draw_camera_path(11, v, false);
  v.dark_offset = 0.02;
  EXPECT_LT(pedestal_for_mean(v, 0.45), 0.021);
}

// The sensor offset is raised by the gain of a dim frame: on a dark frame it
// leaves a pedestal that is a large share of the signal (the independent dark
// clear frames: 6% of full scale, half their mean), on a daylit one a small
// one, and it never lowers the drawn black level.
TEST(SimCapture, TheSensorOffsetIsALargerShareOfADimFrame) {
  CaptureVariation v;
  v.dark_offset = 0.011;
  cv::Mat dim(48, 64, CV_8UC3, cv::Scalar::all(16)), bright(48, 64, CV_8UC3, cv::Scalar::all(115));
  apply_capture(dim, v);
  apply_capture(bright, v);
  const double dim_lift = cv::mean(dim)[1] - 16, bright_lift = cv::mean(bright)[1] - 115;
  EXPECT_NEAR(dim_lift / 255, 0.06, 0.01);            // 0.011 x 0.35 / (16 / 255)
  EXPECT_GT(dim_lift / cv::mean(dim)[1], 0.4);        // about half of the dim frame's mean
  EXPECT_LT(bright_lift / cv::mean(bright)[1], 0.03);  // a daylit frame barely moves
  EXPECT_NEAR(pedestal_for_mean(v, 0.001), 0.088, 1e-9);  // the gain stops at x8
  v.dark_offset = 0.05;
  EXPECT_NEAR(pedestal_for_mean(v, 0.01), 0.1, 1e-9);  // and the pedestal at 10%
  v.black_level = 0.07;
  EXPECT_NEAR(pedestal_for_mean(v, 0.9), 0.07, 1e-9);
}

// A wide set with the camera path keeps the wide set's classes and poses,
// says so in meta.json, and is refused without --wide-variation.
TEST(SimClassifierSet, TheCameraPathWidensAWideSet) {
  const fs::path wide = temp_dir("sim_classifier_wide_only"), cam = temp_dir("sim_classifier_camera_path");
  SimulateOptions o;
  o.scale = 0.2;
  o.wide_variation = true;
  o.out_dir = wide.string();
  simulate_classifier_set(o, 4);
  o.camera_path = true;
  o.out_dir = cam.string();
  simulate_classifier_set(o, 4);
  std::ifstream meta((cam / "meta.json").string());
  const auto m = nlohmann::json::parse(meta);
  EXPECT_EQ(m.value("classifier_set", nlohmann::json::object()).value("camera_path", nlohmann::json()), true) << m;
  EXPECT_EQ(data_lines(wide / "index.csv"), data_lines(cam / "index.csv"));  // same poses, strengths, classes
  int changed = 0;
  for (int i = 0; i < 4; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    const cv::Mat a = cv::imread((wide / "normal" / name).string()), b = cv::imread((cam / "normal" / name).string());
    changed += cv::norm(a, b, cv::NORM_L1) / a.total() > 1.0;
  }
  EXPECT_GE(changed, 2);
  // Without the flat pedestal: the same poses and classes, and meta.json says so.
  const fs::path flat_off = temp_dir("sim_classifier_camera_path_no_flat_pedestal");
  o.flat_pedestal = false;
  o.out_dir = flat_off.string();
  simulate_classifier_set(o, 4);
  std::ifstream meta_off((flat_off / "meta.json").string());
  const auto m_off = nlohmann::json::parse(meta_off);
  EXPECT_EQ(m_off.value("classifier_set", nlohmann::json::object()).value("flat_pedestal", nlohmann::json()), false)
      << m_off;
  EXPECT_EQ(m.value("classifier_set", nlohmann::json::object()).value("flat_pedestal", nlohmann::json()), true) << m;
  EXPECT_EQ(data_lines(cam / "index.csv"), data_lines(flat_off / "index.csv"));
  o.flat_pedestal = true;
  o.wide_variation = false;
  EXPECT_THROW(simulate_classifier_set(o, 1), std::invalid_argument);
}
