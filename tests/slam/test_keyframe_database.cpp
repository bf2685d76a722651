// The keyframe database and the relocaliser on their own: the right keyframe
// for a revisited view of the rendered room, covisibility grouping, indexing
// by local mapping and removal on culling, and a PnP relocalisation after a
// jump of the camera.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <random>

#include "aie/place/vocabulary.hpp"
#include "aie/slam/data/keyframe_database.hpp"
#include "aie/slam/data/map.hpp"
#include "aie/slam/feature/orb_extractor.hpp"
#include "aie/slam/module/local_mapping.hpp"
#include "aie/slam/module/relocalizer.hpp"
#include "map_fixture.hpp"
#include "synthetic_scene.hpp"

namespace aie::slam {
namespace {

const aie::place::Vocabulary& vocabulary() {
  static const aie::place::Vocabulary voc = aie::place::Vocabulary::load(AIE_SHIPPED_VOCABULARY);
  return voc;
}

// A frame of the rendered room with the core's default features.
Frame rendered_frame(const test::SyntheticRoom& room, const Eigen::Isometry3d& T_wc, uint64_t id) {
  static const OrbExtractor extractor{OrbParams{}};
  const auto camera = std::make_shared<const CameraGeometry>(test::test_camera());
  static const auto pyramid = std::make_shared<const ScalePyramid>(8, 1.2);
  cv::Mat gray = room.render(test::test_camera(), T_wc);
  if (gray.channels() == 3) cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);
  auto f = std::make_shared<Features>();
  extractor.extract(gray, f->keypoints, f->descriptors);
  for (const auto& kp : f->keypoints) f->undistorted.emplace_back(kp.pt.x, kp.pt.y);
  f->grid.build(f->undistorted, *camera);
  return test::assemble_frame(id, T_wc.inverse(), camera, pyramid, f);
}

// The room seen along a 1 m circle, one keyframe every 10 frames (15 degrees
// of the lap); the frames between them are the revisits: the nearest
// keyframe is the one the database must rank first.
TEST(KeyFrameDatabase, RanksTheNearestKeyframeFirstForARevisitedView) {
  const test::SyntheticRoom room(8, 8, 3, 7);
  const auto truth = test::circle_trajectory(240, 20.0, 1.0, 12.0);
  auto map = std::make_shared<Map>(0);
  KeyFrameDatabase db(vocabulary().word_count());
  std::vector<std::shared_ptr<KeyFrame>> keyframes;
  for (size_t i = 0; i < truth.size(); i += 10) {
    auto kf = std::make_shared<KeyFrame>(keyframes.size(), 0, rendered_frame(room, truth[i].T_world_cam, i));
    db.add(map, kf, compute_words(vocabulary(), kf->features->descriptors));
    map->add_keyframe(kf);
    keyframes.push_back(kf);
  }
  ASSERT_EQ(db.size(), 24u);
  int right = 0, queries = 0;
  for (size_t i = 3; i < truth.size(); i += 20) {  // 3 frames (4.5 degrees) past a keyframe
    Frame frame = rendered_frame(room, truth[i].T_world_cam, 1000 + i);
    const auto words = compute_words(vocabulary(), frame.features->descriptors);
    const auto candidates = db.relocalisation_candidates(words->bow);
    ASSERT_FALSE(candidates.empty()) << "frame " << i;
    ++queries;
    if (candidates.front().keyframe->id == i / 10) ++right;
  }
  std::printf("nearest keyframe ranked first for %d of %d views\n", right, queries);
  EXPECT_GE(right, 0.9 * queries) << right << " of " << queries;

  // Erased keyframes are no longer returned.
  db.erase(5);
  EXPECT_EQ(db.size(), 23u);
  EXPECT_FALSE(db.contains(5));
  Frame frame = rendered_frame(room, truth[51].T_world_cam, 2000);
  for (const auto& c : db.relocalisation_candidates(compute_words(vocabulary(), frame.features->descriptors)->bow))
    EXPECT_NE(c.keyframe->id, 5u);
}

// Random descriptors per world point, shared by every view of it: the
// fixture's frames then match by words as real views of one place do.
struct DescribedFixture : test::MapFixture {
  cv::Mat descriptors;
  explicit DescribedFixture(int n, unsigned seed = 3) {
    make_points(n);
    descriptors.create(n, 32, CV_8U);
    cv::RNG rng(seed);
    rng.fill(descriptors, cv::RNG::UNIFORM, 0, 256);
  }
  Frame frame(uint64_t id, const Eigen::Isometry3d& T_cw, double noise_px) {
    Frame f = make_frame(id, T_cw, noise_px);
    auto features = std::make_shared<Features>(*f.features);
    features->descriptors = descriptors.clone();
    f.features = features;
    return f;
  }
};

// A keyframe of `map` seeing every fixture point, as local mapping leaves it.
std::shared_ptr<KeyFrame> keyframe_with_points(DescribedFixture& fx, Map& map, uint64_t id, const Eigen::Isometry3d& T_cw) {
  auto kf = std::make_shared<KeyFrame>(id, map.id, fx.frame(id, T_cw, 0.0));
  map.add_keyframe(kf);
  for (size_t i = 0; i < fx.world_points.size(); ++i) {
    auto mp = std::make_shared<MapPoint>(1000 * id + i, map.id, fx.world_points[i], kf.get());
    mp->add_observation(kf.get(), static_cast<int>(i));
    mp->descriptor = fx.descriptors.row(static_cast<int>(i)).clone();
    mp->update_normal_and_depth();
    kf->map_points[i] = mp;
    map.add_point(mp);
  }
  return kf;
}

// The place the relocaliser tests come back to: one keyframe seeing the 300
// fixture points from row pose 0, in a map and indexed in the database.
struct MappedPlace {
  DescribedFixture fx{300};
  std::shared_ptr<Map> map = std::make_shared<Map>(0);
  KeyFrameDatabase db{vocabulary().word_count()};
  std::shared_ptr<KeyFrame> kf = keyframe_with_points(fx, *map, 0, test::row_pose(0));
  MappedPlace() { db.add(map, kf, compute_words(vocabulary(), kf->features->descriptors)); }
};

// Of a group of covisible keyframes only the best scored is returned, with the
// group's accumulated score; an unconnected keyframe stands alone.
TEST(KeyFrameDatabase, ReturnsTheBestKeyframeOfEachCovisibleGroup) {
  DescribedFixture fx(200);
  auto map = std::make_shared<Map>(0);
  KeyFrameDatabase db(vocabulary().word_count());
  auto full = std::make_shared<KeyFrame>(0, 0, fx.frame(0, test::row_pose(0), 0.0));
  // The neighbour shares 180 of the 200 descriptors (the rest replaced).
  Frame partial_frame = fx.frame(1, test::row_pose(1), 0.0);
  auto partial_features = std::make_shared<Features>(*partial_frame.features);
  partial_features->descriptors = fx.descriptors.clone();
  cv::RNG rng(99);
  rng.fill(partial_features->descriptors.rowRange(180, 200), cv::RNG::UNIFORM, 0, 256);
  partial_frame.features = partial_features;
  auto partial = std::make_shared<KeyFrame>(1, 0, partial_frame);
  map->add_keyframe(full);
  map->add_keyframe(partial);
  full->covisibility[1] = {partial.get(), 100};
  partial->covisibility[0] = {full.get(), 100};
  db.add(map, full, compute_words(vocabulary(), full->features->descriptors));
  db.add(map, partial, compute_words(vocabulary(), partial->features->descriptors));

  const auto query = compute_words(vocabulary(), fx.descriptors);
  auto candidates = db.relocalisation_candidates(query->bow);
  ASSERT_EQ(candidates.size(), 1u);
  EXPECT_EQ(candidates[0].keyframe->id, 0u);
  EXPECT_NEAR(candidates[0].score, 1.0, 1e-9);
  EXPECT_GT(candidates[0].accumulated, 1.5);  // its own 1 plus the neighbour's ~0.9

  // Without the edge each is its own group, and the weaker one is within 75% of the best.
  full->covisibility.clear();
  partial->covisibility.clear();
  candidates = db.relocalisation_candidates(query->bow);
  ASSERT_EQ(candidates.size(), 2u);
  EXPECT_EQ(candidates[0].keyframe->id, 0u);
  EXPECT_EQ(candidates[1].keyframe->id, 1u);
}

// Local mapping indexes the keyframe it takes and removes the ones it culls.
TEST(KeyFrameDatabase, LocalMappingIndexesWhatItTakesAndRemovesWhatItCulls) {
  DescribedFixture fx(60);
  auto map = std::make_shared<Map>(0);
  std::vector<std::shared_ptr<KeyFrame>> kfs;
  for (int k = 0; k < 5; ++k) {
    kfs.push_back(std::make_shared<KeyFrame>(k, 0, fx.frame(k, test::row_pose(k), 0.0)));
    map->add_keyframe(kfs.back());
  }
  // Every point seen by all five: any keyframe but the origin is redundant.
  for (size_t i = 0; i < fx.world_points.size(); ++i) {
    auto mp = std::make_shared<MapPoint>(i, 0, fx.world_points[i], kfs[0].get());
    for (auto& kf : kfs) {
      kf->map_points[i] = mp;
      mp->add_observation(kf.get(), static_cast<int>(i));
    }
    mp->descriptor = fx.descriptors.row(static_cast<int>(i)).clone();
    mp->update_normal_and_depth();
    map->add_point(mp);
  }
  for (auto& kf : kfs) kf->update_connections();
  KeyFrameDatabase db(vocabulary().word_count());
  for (int k : {2, 3}) db.add(map, kfs[k], compute_words(vocabulary(), kfs[k]->features->descriptors));
  Config config;
  config.deterministic = true;
  Atlas atlas;
  StepTimes times;
  LocalMapping mapping(config, atlas, times, &db, &vocabulary());
  mapping.insert(map, {kfs[1]});
  mapping.process_pending();
  EXPECT_TRUE(db.contains(1));
  ASSERT_TRUE(kfs[1]->words);
  EXPECT_FALSE(kfs[1]->words->bow.empty());
  EXPECT_TRUE(kfs[2]->bad);
  EXPECT_FALSE(db.contains(2));
  EXPECT_FALSE(db.contains(3));
  EXPECT_EQ(db.size(), 1u);
}

// A frame 25 cm and 4 degrees away from the keyframe that mapped the place
// (no motion model could bridge that): the database finds the keyframe, PnP
// and the pose optimisation put the frame where it is.
TEST(Relocalizer, FindsThePoseAfterAJumpByPnp) {
  MappedPlace place;
  DescribedFixture& fx = place.fx;
  const Relocalizer relocalizer(vocabulary(), place.db, 50);
  std::mt19937 rng(4);
  const Eigen::Isometry3d truth = test::perturbed(test::row_pose(0), 0.25, 4.0, rng);
  Frame frame = fx.frame(7, truth, 0.5);
  frame.T_cw = Eigen::Isometry3d::Identity();  // nothing known of the pose
  const auto candidates = relocalizer.candidates(frame);
  ASSERT_EQ(candidates.size(), 1u);
  const Relocalizer::Attempt a = relocalizer.try_candidate(frame, candidates[0]);
  EXPECT_TRUE(a.accepted);
  EXPECT_GE(a.bow_matches, 250);
  EXPECT_GE(a.inliers, 250);
  EXPECT_LT(test::translation_error(frame.T_cw, truth), 0.01);
  EXPECT_LT(test::rotation_error_deg(frame.T_cw, truth), 0.2);
  EXPECT_EQ(frame.matched_inliers(), a.inliers);
}

// A view of another place (other descriptors at the same pixels) finds no
// candidate worth a pose; a view of too few matches is refused and leaves no matches.
TEST(Relocalizer, RefusesAViewOfAnotherPlace) {
  MappedPlace place;
  DescribedFixture& fx = place.fx;
  const Relocalizer relocalizer(vocabulary(), place.db, 50);
  DescribedFixture other(300, 77);
  Frame frame = other.frame(7, test::row_pose(0), 0.5);
  for (const auto& c : relocalizer.candidates(frame)) {
    const Relocalizer::Attempt a = relocalizer.try_candidate(frame, c);
    EXPECT_FALSE(a.accepted);
    EXPECT_EQ(frame.matched_inliers(), 0);
  }
  // 40 of the 300 points are the mapped ones: too few for 50 inliers.
  Frame few = other.frame(8, test::row_pose(0), 0.5);
  auto features = std::make_shared<Features>(*few.features);
  fx.descriptors.rowRange(0, 40).copyTo(features->descriptors.rowRange(0, 40));
  few.features = features;
  const auto candidates = relocalizer.candidates(few);
  ASSERT_EQ(candidates.size(), 1u);
  const Relocalizer::Attempt a = relocalizer.try_candidate(few, candidates[0]);
  EXPECT_FALSE(a.accepted);
  EXPECT_LE(a.bow_matches, 40);
  EXPECT_EQ(few.matched_inliers(), 0);
}

}  // namespace
}  // namespace aie::slam
