// Map files (slam/io) on a real atlas: a run on the rendered room is saved
// and loaded with the same keyframes, keypoints, descriptors, points,
// observations, covisibility, spanning tree and bags of words, and a frame
// relocalises in the loaded atlas to the pose the run gave it; a camera
// elsewhere gets the relocalisation window before a new map.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "aie/slam/io/map_file.hpp"
#include "aie/slam/system.hpp"
#include "map_file_testing.hpp"
#include "synthetic_scene.hpp"

namespace aie::slam {
namespace {

using test::expect_same_graph;
using test::TempDir;
using test::write;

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

// A loaded map that the camera is not in: the first second of frames is
// relocalisation only (no start of a new map while the loaded one may still
// be found), then the initialiser starts a second map; localisation only
// never does, and makes no keyframe.
TEST(MapFile, AnotherPlaceGetsTheRelocalisationWindowBeforeANewMap) {
  const Made& m = made();
  test::SyntheticRoom elsewhere(6, 10, 3, 11);
  const auto path = test::circle_trajectory(60, kFps, 1.5, 8.0);
  std::vector<cv::Mat> images;
  for (const auto& p : path) images.push_back(elsewhere.render(test::test_camera(), p.T_world_cam));
  for (const bool localisation_only : {false, true}) {
    Config c = config();
    c.localisation_only = localisation_only;
    System slam(test::test_camera(), c);
    slam.adopt_atlas(m.atlas);
    double first_ok = -1;
    for (size_t i = 0; i < images.size(); ++i) {
      const TrackResult r = slam.track(images[i], i / kFps);
      if (r.state == TrackingState::Ok && first_ok < 0) first_ok = i / kFps;
      EXPECT_FALSE(r.relocalized) << "frame " << i;
    }
    const Stats st = slam.stats();
    if (localisation_only) {
      EXPECT_LT(first_ok, 0);
      EXPECT_EQ(st.maps, 1);
      EXPECT_EQ(st.keyframes, st.keyframes_loaded);
    } else {
      // A new map once the window is over (the room's own tracking may start more than one).
      EXPECT_GE(first_ok, c.relocalisation_window_s);
      EXPECT_GE(st.maps, 2);
      EXPECT_GT(st.keyframes, st.keyframes_loaded);
      std::printf("elsewhere: first pose at %.2f s, %d maps, %d of %d frames tracked, %zu collapses\n", first_ok,
                  st.maps, st.frames_tracked, st.frames, st.collapses.size());
    }
    EXPECT_GE(st.relocalisation_attempts, static_cast<int>(c.relocalisation_window_s * kFps));
  }
}

// With local mapping in its thread (the ThreadSanitizer pass runs this one):
// a loaded atlas is tracked from its first frame, localisation only makes no
// keyframe, and without it local mapping takes the new keyframes into the
// loaded map (and may cull loaded ones out of the database meanwhile).
TEST(MapFile, ALoadedAtlasIsTrackedWithLocalMappingInItsThread) {
  const Made& m = made();
  for (const bool localisation_only : {true, false}) {
    Config c;
    c.threaded = true;
    c.localisation_only = localisation_only;
    System slam(test::test_camera(), c);
    slam.adopt_atlas(m.atlas);
    int tracked = 0;
    for (int i = 30; i < kFrames; ++i) tracked += slam.track(m.images[i], i / kFps).state == TrackingState::Ok;
    slam.shutdown();
    const Stats st = slam.stats();
    EXPECT_GE(tracked, kFrames - 30 - 2) << (localisation_only ? "localisation only" : "mapping");
    EXPECT_EQ(st.maps, 1);
    ASSERT_FALSE(st.relocalisations.empty());
    EXPECT_LE(st.relocalisations.front().timestamp, 30 / kFps + 0.25);
    if (localisation_only) {
      EXPECT_EQ(st.keyframes, st.keyframes_loaded);
      EXPECT_EQ(st.keyframes_indexed, st.keyframes_loaded);
    }
    // What the system holds afterwards still saves and decodes.
    EXPECT_NO_THROW(io::decode_atlas(io::encode_atlas(slam.export_atlas()), "after"));
  }
}

}  // namespace
}  // namespace aie::slam
