#include "aie/camera/pinhole_camera.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <cstdio>
#include <string>

using aie::camera::PinholeCamera;

namespace {
const std::string kFixtures = std::string(AIE_SOURCE_DIR) + "/tests/fixtures/camera/";

std::string error_of(const std::string& file) {
  try {
    aie::camera::load_camera_yaml(kFixtures + file);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(PinholeCamera, ProjectMatchesOpenCV) {
  const PinholeCamera cam = aie::camera::paper_camera(true);
  ASSERT_TRUE(cam.has_distortion());
  const cv::Matx33d K(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << cam.k1, cam.k2, cam.p1, cam.p2, cam.k3);
  std::vector<cv::Point3d> pts;
  for (double x = -0.5; x <= 0.5; x += 0.25)
    for (double y = -0.4; y <= 0.4; y += 0.2) pts.emplace_back(x, y, 1.0 + 0.3 * x);
  std::vector<cv::Point2d> cv_px;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, cv_px);
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d px = cam.project({pts[i].x, pts[i].y, pts[i].z});
    EXPECT_NEAR(px.x(), cv_px[i].x, 1e-9);
    EXPECT_NEAR(px.y(), cv_px[i].y, 1e-9);
  }
}

TEST(PinholeCamera, UndistortInvertsDistortOverTheWholeImage) {
  const PinholeCamera cam = aie::camera::paper_camera(true);
  double worst = 0;
  for (int v = 0; v < cam.height; v += 20)
    for (int u = 0; u < cam.width; u += 20) {
      const Eigen::Vector2d d(u, v);
      const Eigen::Vector2d back = cam.distort(cam.undistort(d));
      worst = std::max(worst, (back - d).norm());
    }
  EXPECT_LT(worst, 1e-6);
  // Distortion is real: a corner moves by many pixels.
  EXPECT_GT((cam.undistort({0, 0}) - Eigen::Vector2d(0, 0)).norm(), 20.0);
}

TEST(PinholeCamera, UnprojectGivesTheRayThatProjectsBack) {
  const PinholeCamera cam = aie::camera::paper_camera(true);
  const Eigen::Vector2d px(600.5, 30.25);
  const Eigen::Vector3d ray = cam.unproject(px);
  EXPECT_DOUBLE_EQ(ray.z(), 1.0);
  EXPECT_LT((cam.project(ray * 2.7) - px).norm(), 1e-6);
}

TEST(PinholeCamera, NoDistortionIsIdentity) {
  const PinholeCamera cam = aie::camera::paper_camera(false);
  EXPECT_FALSE(cam.has_distortion());
  EXPECT_EQ(cam.distort({12.5, 400}), Eigen::Vector2d(12.5, 400));
  const Eigen::Vector2d px = cam.project({0.1, -0.2, 2.0});
  EXPECT_NEAR(px.x(), cam.fx * 0.05 + cam.cx, 1e-12);
  EXPECT_NEAR(px.y(), cam.fy * -0.1 + cam.cy, 1e-12);
  EXPECT_EQ(cam.K()(0, 2), cam.cx);
}

TEST(PinholeCamera, PaperCalibration) {
  const PinholeCamera cam = aie::camera::paper_camera(true);
  EXPECT_EQ(cam.width, 640);
  EXPECT_EQ(cam.height, 480);
  EXPECT_DOUBLE_EQ(cam.fx, 615.370616);
  EXPECT_DOUBLE_EQ(cam.fy, 614.814093);
  EXPECT_DOUBLE_EQ(cam.cx, 317.848201);
  EXPECT_DOUBLE_EQ(cam.cy, 239.591827);
  EXPECT_DOUBLE_EQ(cam.k1, -0.286117);
  EXPECT_DOUBLE_EQ(cam.p2, 0.001407);
  EXPECT_DOUBLE_EQ(cam.fps, 20.0);
}

TEST(CameraYaml, ReadsOldOrbSlamKeys) {
  const PinholeCamera c = aie::camera::load_camera_yaml(kFixtures + "orbslam3_old.yaml");
  EXPECT_DOUBLE_EQ(c.fx, 517.306408);
  EXPECT_DOUBLE_EQ(c.cy, 255.313989);
  EXPECT_DOUBLE_EQ(c.k3, 1.163314);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_DOUBLE_EQ(c.fps, 30.0);
  EXPECT_TRUE(c.rgb);
}

TEST(CameraYaml, ReadsV1Keys) {
  const PinholeCamera c = aie::camera::load_camera_yaml(kFixtures + "orbslam3_v1.yaml");
  EXPECT_DOUBLE_EQ(c.fx, 458.654);
  EXPECT_DOUBLE_EQ(c.p2, 1.76187114e-05);
  EXPECT_DOUBLE_EQ(c.k3, 0.0);
  EXPECT_EQ(c.width, 752);
  EXPECT_DOUBLE_EQ(c.fps, 20.0);  // an integer value is accepted
  EXPECT_FALSE(c.rgb);
}

TEST(CameraYaml, SaveThenLoadRoundTrips) {
  const std::string path = std::string(AIE_BINARY_DIR) + "/test_camera_roundtrip.yaml";
  PinholeCamera cam = aie::camera::paper_camera(true);
  cam.rgb = true;
  aie::camera::save_camera_yaml(cam, path);
  const PinholeCamera back = aie::camera::load_camera_yaml(path);
  EXPECT_NEAR(back.fx, cam.fx, 1e-9);
  EXPECT_NEAR(back.cy, cam.cy, 1e-9);
  EXPECT_NEAR(back.k1, cam.k1, 1e-12);
  EXPECT_NEAR(back.p1, cam.p1, 1e-12);
  EXPECT_EQ(back.width, 640);
  EXPECT_EQ(back.height, 480);
  EXPECT_DOUBLE_EQ(back.fps, 20.0);
  EXPECT_TRUE(back.rgb);
  std::remove(path.c_str());
}

TEST(CameraYaml, ErrorsNameTheFileAndTheKey) {
  const std::string missing = error_of("missing_fy.yaml");
  EXPECT_NE(missing.find("missing_fy.yaml"), std::string::npos) << missing;
  EXPECT_NE(missing.find("Camera.fy"), std::string::npos) << missing;

  const std::string bad = error_of("bad_fx.yaml");
  EXPECT_NE(bad.find("Camera1.fx"), std::string::npos) << bad;
  EXPECT_NE(bad.find("not a number"), std::string::npos) << bad;

  const std::string fisheye = error_of("fisheye.yaml");
  EXPECT_NE(fisheye.find("KannalaBrandt8"), std::string::npos) << fisheye;

  EXPECT_NE(error_of("no_such_file.yaml").find("not found"), std::string::npos);
  EXPECT_NE(error_of("not_yaml.yaml").find("not_yaml.yaml"), std::string::npos);
}
