// Map files (slam/io) refused, each with the file's name and the reason: not
// a map file, cut short, corrupt (a flipped byte, ids that do not hold
// together), another format version, vocabulary, image size or
// intrinsics; a refused file leaves the system as it was. Saving goes
// through a temporary file. The fuzz target's seed is what the encoder makes
// of a small atlas.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <boost/filesystem.hpp>

#include "aie/slam/io/map_file.hpp"
#include "aie/slam/system.hpp"
#include "map_file_testing.hpp"

namespace aie::slam {
namespace {

using test::TempDir;
using test::write;

Config config() {
  Config c;
  c.deterministic = true;
  return c;
}

// The seed's atlas with the shipped vocabulary's identity: one a system
// with the paper's camera adopts.
AtlasSnapshot small_atlas() {
  AtlasSnapshot a = test::two_keyframes();
  a.vocabulary_hash = System(aie::camera::paper_camera(false), config()).export_atlas().vocabulary_hash;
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
  const AtlasSnapshot atlas = small_atlas();
  TempDir dir;
  const std::string good = io::encode_atlas(atlas);
  System slam(aie::camera::paper_camera(false), config());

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
  AtlasSnapshot dangling = atlas;
  dangling.maps[0].keyframes[0].point_of_keypoint[0] = static_cast<int64_t>(dangling.next_point_id) + 5;
  write(dir.file("dangling.aiemap"), io::encode_atlas(dangling));
  expect_refused(slam, dir.file("dangling.aiemap"), "corrupt: map 0: keyframe");

  AtlasSnapshot negative = atlas;
  negative.maps[0].points[1].old_views_without_twin = -3;
  write(dir.file("negative.aiemap"), io::encode_atlas(negative));
  expect_refused(slam, dir.file("negative.aiemap"), "corrupt: map 0: point 1: old_views_without_twin is negative (-3)");

  AtlasSnapshot unseen = atlas;
  unseen.maps[0].points[1].visible = 0;  // would make culling's found ratio a division by zero
  write(dir.file("unseen.aiemap"), io::encode_atlas(unseen));
  expect_refused(slam, dir.file("unseen.aiemap"), "corrupt: map 0: point 1: its visible / found counts (0 / ");

  AtlasSnapshot vocabulary = atlas;
  vocabulary.vocabulary_hash ^= 1;
  write(dir.file("vocabulary.aiemap"), io::encode_atlas(vocabulary));
  expect_refused(slam, dir.file("vocabulary.aiemap"), "another vocabulary");

  AtlasSnapshot intrinsics = atlas;
  intrinsics.camera.fx += 10;
  write(dir.file("fx.aiemap"), io::encode_atlas(intrinsics));
  expect_refused(slam, dir.file("fx.aiemap"), "another camera");

  AtlasSnapshot size = atlas;
  size.camera.width = 320;
  write(dir.file("size.aiemap"), io::encode_atlas(size));
  expect_refused(slam, dir.file("size.aiemap"), "320x480 camera");

  // None of them touched the system: the good file still loads into it.
  write(dir.file("good.aiemap"), good);
  EXPECT_NO_THROW(io::load_atlas(slam, dir.file("good.aiemap")));
}

TEST(MapFile, SaveWritesThroughATemporaryAndRefusesAPathItCannotWrite) {
  System slam(aie::camera::paper_camera(false), config());
  slam.adopt_atlas(small_atlas());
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

// A point's count of older keyframes that view it without a twin comes back
// from the file and through adoption, so that a loaded map's revisit makes
// the keyframe decisions the saving run would have made.
TEST(MapFile, APointsOldViewsWithoutATwinComeBack) {
  AtlasSnapshot atlas = small_atlas();
  atlas.maps[0].points[1].old_views_without_twin = 2;
  atlas.maps[0].points[2].old_views_without_twin = 5;
  TempDir dir;
  const std::string path = dir.file("revisit.aiemap");
  write(path, io::encode_atlas(atlas));
  const AtlasSnapshot read = io::read_atlas(path);
  ASSERT_EQ(read.maps.size(), 1u);
  ASSERT_EQ(read.maps[0].points.size(), 3u);
  EXPECT_EQ(read.maps[0].points[0].old_views_without_twin, 0);
  EXPECT_EQ(read.maps[0].points[1].old_views_without_twin, 2);
  EXPECT_EQ(read.maps[0].points[2].old_views_without_twin, 5);
  test::expect_same_graph(atlas, read);

  System slam(aie::camera::paper_camera(false), config());
  io::load_atlas(slam, path);
  test::expect_same_graph(atlas, slam.export_atlas());
}

// The seed is what encode_atlas makes of two_keyframes(): it follows the
// format (AIE_WRITE_MAP_FIXTURE=1 rewrites it after a change of format),
// decodes to the same atlas, and is refused by a run for its vocabulary.
// Its points have no old views without a twin, so it is also the bytes a
// writer made before the map file held them: such a file loads with 0.
TEST(MapFile, TheFuzzSeedIsTheEncodingOfASmallAtlas) {
  const std::string path = std::string(AIE_SOURCE_DIR) + "/tests/fixtures/maps/two_keyframes.aiemap";
  const std::string bytes = io::encode_atlas(test::two_keyframes());
  if (std::getenv("AIE_WRITE_MAP_FIXTURE")) write(path, bytes);
  std::ifstream f(path, std::ios::binary);
  std::stringstream seed;
  seed << f.rdbuf();
  EXPECT_EQ(seed.str(), bytes) << path << " is not encode_atlas(two_keyframes()): AIE_WRITE_MAP_FIXTURE=1 rewrites it";
  test::expect_same_graph(test::two_keyframes(), io::read_atlas(path));
  System slam(aie::camera::paper_camera(false), config());
  expect_refused(slam, path, "another vocabulary");
}
}  // namespace
}  // namespace aie::slam
