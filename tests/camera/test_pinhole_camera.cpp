#include "aie/camera/pinhole_camera.hpp"
#include "aie/camera/orbslam_settings.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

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

namespace {

// load_camera_yaml's error for a calibration of `keys` (640x480 unless they
// give a size); empty when it loads.
std::string calibration_error(const std::string& keys) {
  const std::string path = std::string(AIE_BINARY_DIR) + "/test_camera_calibration.yaml";
  const std::string size =
      keys.find("Camera.width") == std::string::npos ? "Camera.width: 640\nCamera.height: 480\n" : "";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(("%YAML:1.0\n" + size + "Camera.fps: 20\n" + keys).c_str(), f);
    std::fclose(f);
  }
  std::string error;
  try {
    aie::camera::load_camera_yaml(path);
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  std::remove(path.c_str());
  return error;
}

const std::string kIntrinsics = "Camera.fy: 500.0\nCamera.cx: 320.0\nCamera.cy: 240.0\n";

}  // namespace

// A calibration no lens can have is refused naming the key and the value,
// before a run spends any time on it.
TEST(CameraYaml, ACalibrationThatCannotBeACameraIsRefused) {
  EXPECT_EQ(calibration_error("Camera.fx: 500.0\n" + kIntrinsics), "");
  std::string e = calibration_error("Camera.fx: -500.0\n" + kIntrinsics);
  EXPECT_NE(e.find("'Camera.fx' is -500: it must be > 0"), std::string::npos) << e;
  e = calibration_error("Camera.fx: 500.0\nCamera.fy: 500.0\nCamera.cx: -1e9\nCamera.cy: 240.0\n");
  EXPECT_NE(e.find("'Camera.cx' is -1e+09: the principal point must lie within [-640, 1280]"), std::string::npos)
      << e;
  // Found by fuzz_camera_yaml: a width beyond int made the conversion undefined.
  e = calibration_error("Camera.fx: 500.0\n" + kIntrinsics + "Camera.width: 1e22\nCamera.height: 480\n");
  EXPECT_NE(e.find("must be positive integers up to 65536"), std::string::npos) << e;
  e = calibration_error("Camera.fx: 500.0\nCamera.fy: 500.0\nCamera.cx: 320.0\nCamera.cy: 3000\n");
  EXPECT_NE(e.find("'Camera.cy' is 3000"), std::string::npos) << e;
  // Barrel distortion k1 = -1 turns back at a normalised radius of 0.58, which
  // lands 0.38 from the centre, inside the image's 0.8 corner.
  e = calibration_error("Camera.fx: 500.0\n" + kIntrinsics + "Camera.k1: -1.0\n");
  EXPECT_NE(e.find("the radial distortion folds back 192"), std::string::npos) << e;
  EXPECT_NE(e.find("'Camera.k1'"), std::string::npos) << e;
}

// Found by fuzz_camera_yaml: a YAML whose top level is not a map made OpenCV
// assert (cv::Exception, no file named) at the first key looked up.
TEST(CameraYaml, AFileThatIsNotAMapOfKeysIsRefusedNamingIt) {
  const std::string path = std::string(AIE_BINARY_DIR) + "/test_camera_sequence.yaml";
  for (const char* text : {"%YAML:1.0\n- 500\n- 500\n", "%YAML:1.0\n--- 3\n"}) {
    {
      std::FILE* f = std::fopen(path.c_str(), "w");
      std::fputs(text, f);
      std::fclose(f);
    }
    for (const auto& load : {+[](const std::string& p) { aie::camera::load_camera_yaml(p); },
                             +[](const std::string& p) { aie::camera::load_orbslam_settings(p); }}) {
      try {
        load(path);
        ADD_FAILURE() << text << " loaded";
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      }
    }
  }
  std::remove(path.c_str());
}

// OpenCV's YAML parser loops for ever on files of no camera's shape (a second
// document, a line at the margin that is no key; each found by
// fuzz_camera_yaml); such a file is refused naming its line, and one map with
// its markers loads.
TEST(CameraYaml, AFileOfNoCameraShapeIsRefusedNamingTheLine) {
  const std::string path = std::string(AIE_BINARY_DIR) + "/test_camera_documents.yaml";
  const auto write = [&](const std::string& text) {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
  };
  const std::string keys =
      "Camera.fx: 450\nCamera.fy: 450\nCamera.cx: 320\nCamera.cy: 240\nCamera.width: 640\nCamera.height: 480\n"
      "Camera.fps: 20\n";
  for (const auto& [text, line] : std::vector<std::pair<std::string, std::string>>{
           {"%YAML:1.\n----e\n----\n", "line 2"},  // its first document is no map
           {"%YAML:1.0\n---\n- 1\n'--\n-\n", "line 3"},
           {"%YAML:1.0\n---\n" + keys + "...\n-\n", "line 11"},
           {"%YAML:1.0\n---\n" + keys + "# end\n---\nCamera.fx: 500\n", "line 12"},
           {"%YAML:1.0\n---fx: a\"\n--B-S pre-\"\n", "line 2"},  // hung OpenCV in CI
           {"%YAML:1.0\n" + keys + "--B-S pre-\"\n", "line 9"},
           {"%YAML:1.0\n" + keys + "# ORB- A-" + std::string(1, '\0') + "--+\n", "line 9"},
           {"%YAML:1.0\n  Camera.fx: 450\n", "line 2"},
           {"%YAML:1.0\n" + keys + "Camera.k1:-0.2\n", "line 9"},
           {"%YAML:1.0\n" + keys + "Tlr: !!opencv-matrix\n  - 1\n", "line 10"}}) {
    write(text);
    for (const auto& load : {+[](const std::string& p) { aie::camera::load_camera_yaml(p); },
                             +[](const std::string& p) { aie::camera::load_orbslam_settings(p); }}) {
      try {
        load(path);
        ADD_FAILURE() << text << " loaded";
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(path + ": " + line + ": "), std::string::npos) << e.what();
      }
    }
  }
  write("%YAML:1.0\n---\n" + keys + "...\n# the end\n\n");
  EXPECT_DOUBLE_EQ(aie::camera::load_camera_yaml(path).fx, 450);
  std::remove(path.c_str());
}

// The shape check refuses no real camera file: the ones the project ships,
// the independent sequences', and one OpenCV writes with a matrix, a list and
// CRLF line ends.
TEST(CameraYaml, EveryRealCameraFileHasTheShape) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files = {fs::path(AIE_SOURCE_DIR) / "config/cameras/bluerov2_pool.yaml"};
  for (const char* f : {"orbslam3_old.yaml", "orbslam3_v1.yaml", "orbslam3_settings.yaml"}) files.push_back(kFixtures + f);
  for (const auto& d : fs::directory_iterator(fs::path(AIE_SOURCE_DIR) / "tests/fixtures/datasets"))
    if (fs::exists(d.path() / "camera.yaml")) files.push_back(d.path() / "camera.yaml");
  const fs::path shared = fs::path(AIE_SHARED_DATA_DIR) / "sequences";
  if (fs::is_directory(shared))
    for (const auto& d : fs::directory_iterator(shared))
      if (fs::exists(d.path() / "camera.yaml")) files.push_back(d.path() / "camera.yaml");
  // OpenCV cannot write a dotted key, so it writes the matrix and the list and
  // the camera's keys follow them.
  const std::string written = std::string(AIE_BINARY_DIR) + "/test_camera_opencv_written.yaml";
  {
    cv::FileStorage out(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    out << "Tbc" << cv::Mat(cv::Matx34d(1, 0, 0, -0.5, 0, 1, 0, 0.25, 0, 0, 1, 0));
    out << "Sizes" << std::vector<int>{1, -2, 3};
    std::ofstream(written, std::ios::binary)
        << out.releaseAndGetString()
        << "Camera.fx: 450.\nCamera.fy: 450.\nCamera.cx: 320.\nCamera.cy: 240.\nCamera.width: 640\n"
           "Camera.height: 480\nCamera.fps: 20\nCamera.k1: -0.05\n";
  }
  files.push_back(written);
  std::string text;
  {
    std::ifstream in(written, std::ios::binary);
    for (std::string line; std::getline(in, line);) text += line + "\r\n";
  }
  const std::string crlf = std::string(AIE_BINARY_DIR) + "/test_camera_crlf.yaml";
  std::ofstream(crlf, std::ios::binary) << text;
  files.push_back(crlf);
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    EXPECT_NO_THROW(aie::camera::load_camera_yaml(f.string()));
  }
  EXPECT_DOUBLE_EQ(aie::camera::load_camera_yaml(crlf).k1, -0.05);
  std::remove(written.c_str());
  std::remove(crlf.c_str());
}

// The real lenses of the fixtures and the paper load without a warning; what
// is possible but unlikely is warned about, one sentence each.
TEST(CameraYaml, AnImplausibleCalibrationIsWarnedAbout) {
  for (const char* f : {"orbslam3_old.yaml", "orbslam3_v1.yaml"})
    EXPECT_TRUE(aie::camera::calibration_warnings(aie::camera::load_camera_yaml(kFixtures + f)).empty()) << f;
  EXPECT_TRUE(aie::camera::calibration_warnings(aie::camera::paper_camera(true)).empty());
  EXPECT_LT(aie::camera::distortion_fold_radius_px(aie::camera::paper_camera(true)), 0);

  PinholeCamera c = aie::camera::paper_camera(false);
  c.k1 = 1e6;  // pincushion so strong that the corner's ray is 1% of its radius
  auto w = aie::camera::calibration_warnings(c);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("the radial distortion (k1 1e+06"), std::string::npos) << w[0];

  c = aie::camera::paper_camera(false);
  c.fy = 2.0 * c.fx;
  c.cx = 40;
  w = aie::camera::calibration_warnings(c);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NE(w[0].find("far from the image centre"), std::string::npos) << w[0];
  EXPECT_NE(w[1].find("the focal lengths differ"), std::string::npos) << w[1];

  c = aie::camera::paper_camera(false);
  c.fx = c.fy = 50;  // 162 degrees across 640 pixels
  w = aie::camera::calibration_warnings(c);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("field of view"), std::string::npos) << w[0];
}

namespace {

std::string settings_error_of(const std::string& yaml_tail) {
  const std::string path = std::string(AIE_BINARY_DIR) + "/test_camera_bad_settings.yaml";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(("%YAML:1.0\nCamera.fx: 500\nCamera.fy: 500\nCamera.cx: 320\nCamera.cy: 240\n"
                "Camera.width: 640\nCamera.height: 480\nCamera.fps: 20\n" + yaml_tail).c_str(), f);
    std::fclose(f);
  }
  try {
    aie::camera::load_orbslam_settings(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// Intensity-weighted centroid of a single-channel float image.
cv::Point2d centroid(const cv::Mat& img) {
  double sum = 0, sx = 0, sy = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const double v = img.at<float>(y, x);
      sum += v;
      sx += v * x;
      sy += v * y;
    }
  return {sx / sum, sy / sum};
}

}  // namespace

TEST(OrbSlamSettings, ReadsTheOrbExtractorAndResizeKeysOfAWholeSettingsFile) {
  const auto s = aie::camera::load_orbslam_settings(kFixtures + "orbslam3_settings.yaml");
  EXPECT_EQ(s.orb.features, 1500);
  EXPECT_EQ(s.orb.levels, 6);
  EXPECT_DOUBLE_EQ(*s.orb.scale_factor, 1.25);
  EXPECT_EQ(s.orb.ini_fast, 18);
  EXPECT_EQ(s.orb.min_fast, 6);
  EXPECT_EQ(s.new_width, 480);
  EXPECT_EQ(s.new_height, 360);
  EXPECT_TRUE(s.resizes(aie::camera::load_camera_yaml(kFixtures + "orbslam3_settings.yaml")));
}

TEST(OrbSlamSettings, AbsentKeysStayUnset) {
  // EuRoC-style: a new width only; no ORB keys.
  const auto v1 = aie::camera::load_orbslam_settings(kFixtures + "orbslam3_v1.yaml");
  EXPECT_FALSE(v1.orb.features || v1.orb.levels || v1.orb.scale_factor || v1.orb.ini_fast || v1.orb.min_fast);
  EXPECT_EQ(v1.new_width, 600);
  EXPECT_FALSE(v1.new_height);
  const auto old = aie::camera::load_orbslam_settings(kFixtures + "orbslam3_old.yaml");
  EXPECT_EQ(old.orb.features, 1000);
  EXPECT_FALSE(old.orb.levels);
  EXPECT_FALSE(old.resizes(aie::camera::load_camera_yaml(kFixtures + "orbslam3_old.yaml")));
}

TEST(OrbSlamSettings, BadValuesNameTheFileAndTheKey) {
  const std::string few = settings_error_of("ORBextractor.nFeatures: 50\n");
  EXPECT_NE(few.find("test_camera_bad_settings.yaml"), std::string::npos) << few;
  EXPECT_NE(few.find("'ORBextractor.nFeatures' is 50; it must be in 100-20000"), std::string::npos) << few;
  EXPECT_NE(settings_error_of("ORBextractor.nLevels: 2.5\n").find("'ORBextractor.nLevels' must be an integer"),
            std::string::npos);
  EXPECT_NE(settings_error_of("ORBextractor.scaleFactor: \"big\"\n").find("'ORBextractor.scaleFactor' is not a number"),
            std::string::npos);
  EXPECT_NE(settings_error_of("ORBextractor.scaleFactor: 3.0\n").find("must be in 1.05-2"), std::string::npos);
  EXPECT_NE(settings_error_of("ORBextractor.iniThFAST: 5\nORBextractor.minThFAST: 9\n")
                .find("'ORBextractor.minThFAST' must not exceed ORBextractor.iniThFAST"),
            std::string::npos);
  EXPECT_NE(settings_error_of("Camera.newWidth: 0\n").find("'Camera.newWidth' is 0"), std::string::npos);
  EXPECT_EQ(settings_error_of("ORBextractor.nFeatures: 1000\n"), "");
}

// A point's pixel in a frame shrunk by cv::resize is where the resized
// camera projects the point: the calibration follows the images.
TEST(OrbSlamSettings, TheResizedCameraProjectsWhereCvResizeMovesThePixels) {
  const PinholeCamera cam = aie::camera::paper_camera(false);
  const Eigen::Vector3d point(-0.21, 0.13, 1.7);
  const Eigen::Vector2d px = cam.project(point);
  cv::Mat img(cam.height, cam.width, CV_32F);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<float>(y, x) = static_cast<float>(std::exp(-((x - px.x()) * (x - px.x()) + (y - px.y()) * (y - px.y())) / 18.0));
  for (const cv::Size size : {cv::Size(480, 360), cv::Size(320, 240), cv::Size(800, 500)}) {
    cv::Mat small;
    cv::resize(img, small, size, 0, 0, cv::INTER_LINEAR);
    const cv::Point2d seen = centroid(small);
    const PinholeCamera r = aie::camera::resized_camera(cam, size.width, size.height);
    EXPECT_EQ(r.width, size.width);
    EXPECT_EQ(r.height, size.height);
    const Eigen::Vector2d predicted = r.project(point);
    // Scaling cx, cy alone (no pixel-centre shift) is 0.1-0.25 px off here.
    EXPECT_NEAR(predicted.x(), seen.x, 0.03) << size;
    EXPECT_NEAR(predicted.y(), seen.y, 0.03) << size;
  }
}
