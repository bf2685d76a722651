// The frames before the map, posed alone: frames of known poses (the map
// fixture's projections, with a descriptor per point) wait as tracking would
// leave them, and the poser must find their true poses from the first two
// keyframes.
#include <gtest/gtest.h>

#include <map>

#include "aie/slam/module/pre_init_poser.hpp"
#include "map_fixture.hpp"

namespace aie::slam {
namespace {

using test::MapFixture;

constexpr int kFirstKeyframe = 10;   // frame ids: 0..9 before it, 11..14 matched to it
constexpr int kSecondKeyframe = 15;  // the frame that started the map

struct PoserScene {
  MapFixture fx;
  cv::Mat point_descriptors;  // row i: world point i's
  std::vector<std::shared_ptr<KeyFrame>> keyframes;

  PoserScene() {
    fx.make_points(300);
    point_descriptors = random_descriptors(300, 11);
  }
  static cv::Mat random_descriptors(int rows, int seed) {
    cv::Mat d(rows, 32, CV_8U);
    cv::RNG rng(seed);
    rng.fill(d, cv::RNG::UNIFORM, 0, 256);
    return d;
  }
  static Eigen::Isometry3d truth(int id) { return test::row_pose(id, 0.04); }
  // Frame `id` at its true pose; `descriptors` other than the points' make a
  // frame that matches nothing.
  Frame frame(int id, const cv::Mat& descriptors) {
    Frame f = fx.make_frame(id, truth(id), 0.3);
    auto features = std::make_shared<Features>(*f.features);
    features->descriptors = descriptors.clone();
    f.features = features;
    return f;
  }
  Frame frame(int id) { return frame(id, point_descriptors); }
  // The map as the initialiser leaves it: two keyframes that see every point.
  void make_map(const Frame& first, const Frame& second) {
    keyframes = {std::make_shared<KeyFrame>(0, 0, first), std::make_shared<KeyFrame>(1, 0, second)};
    for (size_t i = 0; i < fx.world_points.size(); ++i) {
      auto mp = std::make_shared<MapPoint>(i, 0, fx.world_points[i], keyframes[1].get());
      for (auto& kf : keyframes) {
        kf->map_points[i] = mp;
        mp->add_observation(kf.get(), static_cast<int>(i));
      }
      mp->compute_distinctive_descriptor();
      mp->update_normal_and_depth();
    }
    for (auto& kf : keyframes) kf->update_connections();
  }
};

std::vector<int> identity_matches(size_t n) {
  std::vector<int> m(n);
  for (size_t i = 0; i < n; ++i) m[i] = static_cast<int>(i);
  return m;
}

// Tracking's sequence: reference 0 with frames 1..4 matched to it, replaced
// by reference 5 (6..9 matched), replaced by reference 10 (11..14 matched),
// then frame 15 starts the map. Record i is frame i. `descriptors_of(id)`
// gives each frame's descriptors.
void wait_as_tracking_does(PoserScene& scene, PreInitPoser& poser,
                           const std::function<cv::Mat(int)>& descriptors_of) {
  Frame reference = scene.frame(0, descriptors_of(0));
  for (int id = 1; id < kSecondKeyframe; ++id) {
    const Frame f = scene.frame(id, descriptors_of(id));
    if (id % 5 == 0) {
      poser.replace_reference(reference.id, reference, f.timestamp);
      reference = f;
    } else {
      poser.add_matched(id, f, identity_matches(f.size()));
    }
  }
}

std::map<size_t, Eigen::Isometry3d> posed_by_record(const std::vector<PreInitPoser::PosedFrame>& posed) {
  std::map<size_t, Eigen::Isometry3d> out;
  for (const auto& p : posed) out[p.record] = p.T_cw;
  return out;
}

TEST(PreInitPoser, PosesEveryFrameBeforeTheMapFromItsFirstTwoKeyframes) {
  PoserScene scene;
  PreInitPoser poser{Config{}};
  wait_as_tracking_does(scene, poser, [&](int) { return scene.point_descriptors; });
  EXPECT_EQ(poser.waiting(), 14u);  // 0..14 but the reference 10
  const Frame first = scene.frame(kFirstKeyframe);
  scene.make_map(first, scene.frame(kSecondKeyframe));
  const auto posed = posed_by_record(poser.pose(first, *scene.keyframes[0], *scene.keyframes[1], 0.05 * kSecondKeyframe));
  EXPECT_EQ(poser.waiting(), 0u);
  ASSERT_EQ(posed.size(), 14u);
  for (const auto& [record, T_cw] : posed) {
    ASSERT_NE(record, static_cast<size_t>(kFirstKeyframe));
    const Eigen::Isometry3d truth = PoserScene::truth(static_cast<int>(record));
    EXPECT_LT(test::translation_error(T_cw, truth), 0.01) << "frame " << record;
    EXPECT_LT(test::rotation_error_deg(T_cw, truth), 0.1) << "frame " << record;
  }
}

// The walk back goes frame by frame: once one frame cannot be tracked, the
// frames before it stay unposed, while the frames after the first keyframe
// are posed through their matches regardless.
TEST(PreInitPoser, TheBackwardWalkStopsAtTheFirstFrameItCannotTrack) {
  PoserScene scene;
  PreInitPoser poser{Config{}};
  const cv::Mat unrelated = PoserScene::random_descriptors(300, 99);
  wait_as_tracking_does(scene, poser, [&](int id) { return id == 6 ? unrelated : scene.point_descriptors; });
  const Frame first = scene.frame(kFirstKeyframe);
  scene.make_map(first, scene.frame(kSecondKeyframe));
  const auto posed = posed_by_record(poser.pose(first, *scene.keyframes[0], *scene.keyframes[1], 0.05 * kSecondKeyframe));
  std::vector<size_t> records;
  for (const auto& [record, T_cw] : posed) records.push_back(record);
  EXPECT_EQ(records, (std::vector<size_t>{7, 8, 9, 11, 12, 13, 14}));
}

TEST(PreInitPoser, KeepsTwoSecondsBeforeTheNewReferenceAtMost) {
  PoserScene scene;
  PreInitPoser poser{Config{}};
  const Frame old_reference = scene.frame(0);  // t = 0
  poser.add_matched(1, scene.frame(1), identity_matches(300));  // t = 0.05
  poser.replace_reference(0, old_reference, kBackwardWindowS + 0.01);
  EXPECT_EQ(poser.waiting(), 1u);  // frame 1 only
  poser.replace_reference(2, scene.frame(2), kBackwardWindowS + 1);
  EXPECT_EQ(poser.waiting(), 0u);
}

TEST(PreInitPoser, KeepsNothingWhenFramesBeforeInitAreNotPosed) {
  PoserScene scene;
  Config config;
  config.pose_frames_before_init = false;
  PreInitPoser poser{config};
  wait_as_tracking_does(scene, poser, [&](int) { return scene.point_descriptors; });
  EXPECT_EQ(poser.waiting(), 0u);
}

}  // namespace
}  // namespace aie::slam
