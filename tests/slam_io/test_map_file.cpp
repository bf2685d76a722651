// Map files (slam/io): an atlas made by a real run on the rendered room is
// saved and loaded with the same keyframes, points, observations, graph and
// bags of words, and a frame relocalises in the loaded atlas to the pose the
// run gave it; files that are not map files, are cut short or corrupt, or
// are of another format version, vocabulary or camera are refused, each with
// the file's name and the reason.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <boost/filesystem.hpp>

#include "aie/slam/io/map_file.hpp"
#include "aie/slam/system.hpp"
#include "synthetic_scene.hpp"

namespace aie::slam {
namespace {

constexpr double kFps = 20.0;
constexpr int kFrames = 120;

struct Made {
  std::vector<StampedPose> lap;
  std::vector<cv::Mat> images;
  std::vector<StampedPose> trajectory;  // of the run that made the atlas
  AtlasSnapshot atlas;
  int keyframes_indexed = 0;
};

Config config() {
  Config c;
  c.deterministic = true;
  return c;
}

// Most of a lap of the room, tracked once (deterministic), its atlas exported.
const Made& made() {
  static Made m;
  if (!m.images.empty()) return m;
  test::SyntheticRoom scene(8, 8, 3, 7);
  m.lap = test::circle_trajectory(kFrames, kFps, 1.0, 8.0);
  for (const auto& p : m.lap) m.images.push_back(scene.render(test::test_camera(), p.T_world_cam));
  System slam(test::test_camera(), config());
  for (int i = 0; i < kFrames; ++i) slam.track(m.images[i], i / kFps);
  slam.shutdown();
  m.trajectory = slam.trajectory();
  m.atlas = slam.export_atlas();
  m.keyframes_indexed = slam.stats().keyframes_indexed;
  return m;
}

struct TempDir {
  boost::filesystem::path path = boost::filesystem::temp_directory_path() /
                                 boost::filesystem::unique_path("aie-map-file-%%%%-%%%%");
  TempDir() { boost::filesystem::create_directories(path); }
  ~TempDir() {
    boost::system::error_code ec;
    boost::filesystem::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

void write(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f << bytes;
}

// Everything but the bags of words, which a file does not hold.
void expect_same_graph(const AtlasSnapshot& a, const AtlasSnapshot& b) {
  EXPECT_EQ(a.active_map_id, b.active_map_id);
  EXPECT_EQ(a.next_keyframe_id, b.next_keyframe_id);
  EXPECT_EQ(a.next_point_id, b.next_point_id);
  EXPECT_EQ(a.vocabulary_hash, b.vocabulary_hash);
  EXPECT_EQ(a.camera.fx, b.camera.fx);
  EXPECT_EQ(a.camera.width, b.camera.width);
  EXPECT_EQ(a.features.levels, b.features.levels);
  ASSERT_EQ(a.maps.size(), b.maps.size());
  for (size_t m = 0; m < a.maps.size(); ++m) {
    const MapSnapshot& x = a.maps[m];
    const MapSnapshot& y = b.maps[m];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.origin_keyframe_id, y.origin_keyframe_id);
    ASSERT_EQ(x.keyframes.size(), y.keyframes.size());
    for (size_t k = 0; k < x.keyframes.size(); ++k) {
      const KeyFrameSnapshot& p = x.keyframes[k];
      const KeyFrameSnapshot& q = y.keyframes[k];
      ASSERT_EQ(p.id, q.id);
      EXPECT_EQ(p.timestamp, q.timestamp);
      EXPECT_TRUE(p.T_cw.matrix() == q.T_cw.matrix()) << "keyframe " << p.id;
      ASSERT_EQ(p.keypoints.size(), q.keypoints.size());
      for (size_t i = 0; i < p.keypoints.size(); ++i) {
        EXPECT_EQ(p.keypoints[i].pt, q.keypoints[i].pt);
        EXPECT_EQ(p.keypoints[i].octave, q.keypoints[i].octave);
        EXPECT_EQ(p.keypoints[i].angle, q.keypoints[i].angle);
      }
      EXPECT_EQ(cv::norm(p.descriptors, q.descriptors, cv::NORM_HAMMING), 0) << "keyframe " << p.id;
      EXPECT_EQ(p.point_of_keypoint, q.point_of_keypoint) << "keyframe " << p.id;
      EXPECT_EQ(p.has_parent, q.has_parent);
      EXPECT_EQ(p.parent_id, q.parent_id);
      EXPECT_EQ(p.covisibility, q.covisibility) << "keyframe " << p.id;
    }
    ASSERT_EQ(x.points.size(), y.points.size());
    for (size_t i = 0; i < x.points.size(); ++i) {
      const MapPointSnapshot& p = x.points[i];
      const MapPointSnapshot& q = y.points[i];
      ASSERT_EQ(p.id, q.id);
      EXPECT_TRUE(p.position == q.position);
      EXPECT_TRUE(p.normal == q.normal);
      EXPECT_EQ(p.max_distance, q.max_distance);
      EXPECT_EQ(p.reference_keyframe_id, q.reference_keyframe_id);
      EXPECT_EQ(p.first_keyframe_id, q.first_keyframe_id);
      EXPECT_EQ(cv::norm(p.descriptor, q.descriptor, cv::NORM_HAMMING), 0);
      EXPECT_EQ(p.observations, q.observations) << "point " << p.id;
    }
  }
}

TEST(MapFile, ARunsAtlasComesBackWithItsKeyframesPointsGraphAndWords) {
  const Made& m = made();
  ASSERT_EQ(m.atlas.maps.size(), 1u);
  ASSERT_GE(m.atlas.maps[0].keyframes.size(), 5u);
  ASSERT_GE(m.atlas.maps[0].points.size(), 300u);
  TempDir dir;
  const std::string path = dir.file("room.aiemap");
  write(path, io::encode_atlas(m.atlas));
  const AtlasSnapshot read = io::read_atlas(path);
  expect_same_graph(m.atlas, read);

  // Adopted by a new system, exported again: the same atlas, and the words
  // that the system recomputed are those local mapping indexed in the run.
  System slam(test::test_camera(), config());
  io::load_atlas(slam, path);
  EXPECT_EQ(slam.stats().keyframes_indexed, m.keyframes_indexed);
  EXPECT_EQ(slam.stats().keyframes_loaded, static_cast<int>(m.atlas.maps[0].keyframes.size()));
  const AtlasSnapshot again = slam.export_atlas();
  expect_same_graph(m.atlas, again);
  for (size_t k = 0; k < m.atlas.maps[0].keyframes.size(); ++k) {
    EXPECT_FALSE(again.maps[0].keyframes[k].bow.empty());
    EXPECT_EQ(m.atlas.maps[0].keyframes[k].bow, again.maps[0].keyframes[k].bow) << "keyframe " << k;
  }
}

// A frame of the lap, given to a system started in the loaded atlas, is
// relocalised at once, to the pose the run that made the atlas gave it, and
// the same as in a system given the atlas without a file between.
TEST(MapFile, AFrameLocalisesToTheSamePoseBeforeAndAfterSaving) {
  const Made& m = made();
  TempDir dir;
  const std::string path = dir.file("room.aiemap");
  write(path, io::encode_atlas(m.atlas));
  const int frame = 70;
  auto localise = [&](bool from_file) {
    System slam(test::test_camera(), config());
    if (from_file)
      io::load_atlas(slam, path);
    else
      slam.adopt_atlas(m.atlas);
    return slam.track(m.images[frame], 100.0);
  };
  const TrackResult before = localise(false);
  const TrackResult after = localise(true);
  ASSERT_EQ(before.state, TrackingState::Ok);
  ASSERT_EQ(after.state, TrackingState::Ok);
  EXPECT_TRUE(after.relocalized);
  EXPECT_EQ(after.map_id, static_cast<int64_t>(m.atlas.active_map_id));
  EXPECT_LT((before.T_world_cam.translation() - after.T_world_cam.translation()).norm(), 1e-9);
  const StampedPose* run_pose = nullptr;
  for (const auto& p : m.trajectory)
    if (std::abs(p.timestamp - frame / kFps) < 1e-9) run_pose = &p;
  ASSERT_NE(run_pose, nullptr);
  // In map units (the first keyframe's median depth is 1): within 1%.
  EXPECT_LT((run_pose->T_world_cam.translation() - after.T_world_cam.translation()).norm(), 0.01);
}

// The fuzz target's seed (tests/fixtures/maps/two_keyframes.aiemap): two
// keyframes of five keypoints seeing three points, of a made-up vocabulary.
AtlasSnapshot two_keyframes() {
  AtlasSnapshot a;
  a.camera = aie::camera::paper_camera(false);
  a.features = {1000, 8, 1.2, 20, 7};
  a.vocabulary_hash = 0x1234abcd5678ef01ull;
  a.vocabulary_words = 100000;
  MapSnapshot m;
  m.id = 0;
  m.origin_keyframe_id = 0;
  for (int k = 0; k < 2; ++k) {
    KeyFrameSnapshot f;
    f.id = k;
    f.frame_id = 10 * k;
    f.timestamp = 0.5 * k;
    f.T_cw.translation() = Eigen::Vector3d(-0.1 * k, 0, 0);
    f.descriptors = cv::Mat(5, 32, CV_8U);
    for (int i = 0; i < 5; ++i) {
      f.keypoints.emplace_back(100.f + 40 * i + 7 * k, 120.f + 30 * i, 31.f * 1.2f, 10.f * i, 0.01f * i, i % 3);
      for (int b = 0; b < 32; ++b) f.descriptors.at<uint8_t>(i, b) = static_cast<uint8_t>(i * 37 + b * 11 + k);
      f.point_of_keypoint.push_back(i < 3 ? i : -1);
    }
    f.has_parent = k == 1;
    f.parent_id = 0;
    f.covisibility[1 - k] = 3;
    m.keyframes.push_back(f);
  }
  for (int i = 0; i < 3; ++i) {
    MapPointSnapshot p;
    p.id = i;
    p.first_keyframe_id = 1;
    p.reference_keyframe_id = 1;
    p.position = Eigen::Vector3d(0.1 * i, 0.05 * i, 1.0);
    p.normal = Eigen::Vector3d(0, 0, 1);
    p.min_distance = 0.3;
    p.max_distance = 1.5;
    p.descriptor = m.keyframes[1].descriptors.row(i).clone();
    p.visible = 4;
    p.found = 3;
    p.observations = {{0, i}, {1, i}};
    m.points.push_back(p);
  }
  a.maps.push_back(m);
  a.next_keyframe_id = 2;
  a.next_point_id = 3;
  return a;
}

void expect_refused(System& slam, const std::string& path, const std::string& reason) {
  try {
    io::load_atlas(slam, path);
    ADD_FAILURE() << path << " was accepted; expected: " << reason;
  } catch (const io::MapFileError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
    EXPECT_NE(what.find(reason), std::string::npos) << what;
  }
}

TEST(MapFile, FilesThatAreNotThisRunsMapAreRefusedNamingTheFileAndWhy) {
  const Made& m = made();
  TempDir dir;
  const std::string good = io::encode_atlas(m.atlas);
  System slam(test::test_camera(), config());

  write(dir.file("camera.yaml"), "%YAML:1.0\nCamera.fx: 450\n");
  expect_refused(slam, dir.file("camera.yaml"), "not an aie map file");
  expect_refused(slam, dir.file("missing.aiemap"), "cannot be read");

  write(dir.file("cut.aiemap"), good.substr(0, good.size() / 2));
  expect_refused(slam, dir.file("cut.aiemap"), "truncated");
  write(dir.file("header.aiemap"), good.substr(0, 20));
  expect_refused(slam, dir.file("header.aiemap"), "truncated");

  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x10;
  write(dir.file("flipped.aiemap"), flipped);
  expect_refused(slam, dir.file("flipped.aiemap"), "corrupt");

  std::string version = good;
  version[8] = 2;
  write(dir.file("v2.aiemap"), version);
  expect_refused(slam, dir.file("v2.aiemap"), "map format version 2");

  // A well-formed file whose ids do not hold together (a keyframe seeing a
  // point that is not there) is corrupt too, however good its checksum.
  AtlasSnapshot dangling = m.atlas;
  dangling.maps[0].keyframes[0].point_of_keypoint[0] = static_cast<int64_t>(dangling.next_point_id) + 5;
  write(dir.file("dangling.aiemap"), io::encode_atlas(dangling));
  expect_refused(slam, dir.file("dangling.aiemap"), "corrupt: map 0: keyframe");

  AtlasSnapshot vocabulary = m.atlas;
  vocabulary.vocabulary_hash ^= 1;
  write(dir.file("vocabulary.aiemap"), io::encode_atlas(vocabulary));
  expect_refused(slam, dir.file("vocabulary.aiemap"), "another vocabulary");

  AtlasSnapshot intrinsics = m.atlas;
  intrinsics.camera.fx += 10;
  write(dir.file("fx.aiemap"), io::encode_atlas(intrinsics));
  expect_refused(slam, dir.file("fx.aiemap"), "another camera");

  AtlasSnapshot size = m.atlas;
  size.camera.width = 320;
  write(dir.file("size.aiemap"), io::encode_atlas(size));
  expect_refused(slam, dir.file("size.aiemap"), "320x480 camera");

  // None of them touched the system: the good file still loads into it.
  write(dir.file("good.aiemap"), good);
  EXPECT_NO_THROW(io::load_atlas(slam, dir.file("good.aiemap")));
}

TEST(MapFile, SaveWritesThroughATemporaryAndRefusesAPathItCannotWrite) {
  System slam(test::test_camera(), config());
  slam.adopt_atlas(made().atlas);
  TempDir dir;
  const std::string path = dir.file("saved.aiemap");
  io::save_atlas(slam, path);
  EXPECT_NO_THROW(io::read_atlas(path));
  size_t files = 0;
  for (const auto& e : boost::filesystem::directory_iterator(dir.path)) files += e.path().filename() != "" ? 1 : 0;
  EXPECT_EQ(files, 1u) << "a temporary was left behind";
  const std::string bad = dir.file("no_such_folder/saved.aiemap");
  try {
    io::save_atlas(slam, bad);
    ADD_FAILURE() << "saved into a missing folder";
  } catch (const io::MapFileError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(bad + ": cannot be written", 0), 0u) << e.what();
  }
}

// The seed is what encode_atlas makes of two_keyframes(): it follows the
// format (AIE_WRITE_MAP_FIXTURE=1 rewrites it after a change of format),
// decodes to the same atlas, and is refused by a run of another camera.
TEST(MapFile, TheFuzzSeedIsTheEncodingOfASmallAtlas) {
  const std::string path = std::string(AIE_SOURCE_DIR) + "/tests/fixtures/maps/two_keyframes.aiemap";
  const std::string bytes = io::encode_atlas(two_keyframes());
  if (std::getenv("AIE_WRITE_MAP_FIXTURE")) write(path, bytes);
  std::ifstream f(path, std::ios::binary);
  std::stringstream seed;
  seed << f.rdbuf();
  EXPECT_EQ(seed.str(), bytes) << path << " is not encode_atlas(two_keyframes()): AIE_WRITE_MAP_FIXTURE=1 rewrites it";
  expect_same_graph(two_keyframes(), io::read_atlas(path));
  System slam(test::test_camera(), config());
  expect_refused(slam, path, "not for this run");
}

}  // namespace
}  // namespace aie::slam
