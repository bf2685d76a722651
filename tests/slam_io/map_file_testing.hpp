// What the map-file tests share: a scratch folder, writing bytes to a file,
// the comparison of two atlases, and the small atlas of the fuzz seed.
#pragma once

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <boost/filesystem.hpp>

#include "aie/slam/atlas_snapshot.hpp"

namespace aie::slam::test {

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

inline void write(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f << bytes;
}

// Everything but the bags of words, which a file does not hold.
inline void expect_same_graph(const AtlasSnapshot& a, const AtlasSnapshot& b) {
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
      EXPECT_EQ(p.visible, q.visible) << "point " << p.id;
      EXPECT_EQ(p.found, q.found) << "point " << p.id;
      // The keyframe decision's coverage counts these: a loaded map without
      // them makes other keyframes on a revisit than the run that saved it.
      EXPECT_EQ(p.old_views_without_twin, q.old_views_without_twin) << "point " << p.id;
      EXPECT_EQ(p.observations, q.observations) << "point " << p.id;
    }
  }
}

// The fuzz target's seed (tests/fixtures/maps/two_keyframes.aiemap): two
// keyframes of five keypoints seeing three points, of a made-up vocabulary.
inline AtlasSnapshot two_keyframes() {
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

}  // namespace aie::slam::test
