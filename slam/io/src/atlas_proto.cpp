#include "atlas_proto.hpp"

#include <cstring>

namespace aie::slam::io {

namespace {

constexpr size_t kKeypointBytes = 28;
constexpr size_t kDescriptorBytes = 32;

// Little-endian whatever the machine, so that a file reads the same everywhere.
void put_u32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
uint32_t get_u32(const char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}
void put_f32(std::string& out, float f) {
  uint32_t v;
  std::memcpy(&v, &f, 4);
  put_u32(out, v);
}
float get_f32(const char* p) {
  const uint32_t v = get_u32(p);
  float f;
  std::memcpy(&f, &v, 4);
  return f;
}

std::string pack_keypoints(const std::vector<cv::KeyPoint>& keypoints) {
  std::string out;
  out.reserve(keypoints.size() * kKeypointBytes);
  for (const auto& kp : keypoints) {
    put_f32(out, kp.pt.x);
    put_f32(out, kp.pt.y);
    put_f32(out, kp.size);
    put_f32(out, kp.angle);
    put_f32(out, kp.response);
    put_u32(out, static_cast<uint32_t>(kp.octave));
    put_u32(out, static_cast<uint32_t>(kp.class_id));
  }
  return out;
}

std::vector<cv::KeyPoint> unpack_keypoints(const std::string& bytes) {
  std::vector<cv::KeyPoint> out(bytes.size() / kKeypointBytes);
  for (size_t i = 0; i < out.size(); ++i) {
    const char* p = bytes.data() + i * kKeypointBytes;
    cv::KeyPoint& kp = out[i];
    kp.pt.x = get_f32(p);
    kp.pt.y = get_f32(p + 4);
    kp.size = get_f32(p + 8);
    kp.angle = get_f32(p + 12);
    kp.response = get_f32(p + 16);
    kp.octave = static_cast<int32_t>(get_u32(p + 20));
    kp.class_id = static_cast<int32_t>(get_u32(p + 24));
  }
  return out;
}

std::string mat_bytes(const cv::Mat& m) {
  if (m.empty()) return {};
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  return std::string(reinterpret_cast<const char*>(c.data), c.total() * c.elemSize());
}

cv::Mat bytes_mat(const std::string& bytes, int rows) {
  cv::Mat m(rows, static_cast<int>(kDescriptorBytes), CV_8U);
  if (rows > 0) std::memcpy(m.data, bytes.data(), bytes.size());
  return m;
}

void to_proto(const KeyFrameSnapshot& k, v1::KeyFrame& out) {
  out.set_id(k.id);
  out.set_frame_id(k.frame_id);
  out.set_timestamp(k.timestamp);
  const Eigen::Matrix3d R = k.T_cw.rotation();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.add_pose_cw(R(r, c));
  for (int r = 0; r < 3; ++r) out.add_pose_cw(k.T_cw.translation()(r));
  out.set_keypoint_count(static_cast<uint32_t>(k.keypoints.size()));
  out.set_keypoints(pack_keypoints(k.keypoints));
  out.set_descriptors(mat_bytes(k.descriptors));
  for (int64_t p : k.point_of_keypoint) out.add_point_of_keypoint(p);
  out.set_has_parent(k.has_parent);
  out.set_parent_id(k.parent_id);
  for (const auto& [id, w] : k.covisibility) {
    out.add_covisible_ids(id);
    out.add_covisible_weights(w);
  }
}

std::string from_proto(const v1::KeyFrame& in, KeyFrameSnapshot& k) {
  const std::string where = "keyframe " + std::to_string(in.id()) + ": ";
  const size_t n = in.keypoint_count();
  if (in.pose_cw_size() != 12) return where + "a pose of " + std::to_string(in.pose_cw_size()) + " numbers, not 12";
  if (in.keypoints().size() != n * kKeypointBytes) return where + "keypoint bytes do not match its keypoint count";
  if (in.descriptors().size() != n * kDescriptorBytes) return where + "descriptor bytes do not match its keypoint count";
  if (static_cast<size_t>(in.point_of_keypoint_size()) != n) return where + "point slots do not match its keypoint count";
  if (in.covisible_ids_size() != in.covisible_weights_size()) return where + "covisibility ids and weights differ in number";
  k.id = in.id();
  k.frame_id = in.frame_id();
  k.timestamp = in.timestamp();
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = in.pose_cw(3 * r + c);
  k.T_cw = Eigen::Isometry3d::Identity();
  k.T_cw.linear() = R;
  k.T_cw.translation() = Eigen::Vector3d(in.pose_cw(9), in.pose_cw(10), in.pose_cw(11));
  k.keypoints = unpack_keypoints(in.keypoints());
  k.descriptors = bytes_mat(in.descriptors(), static_cast<int>(n));
  k.point_of_keypoint.assign(in.point_of_keypoint().begin(), in.point_of_keypoint().end());
  k.has_parent = in.has_parent();
  k.parent_id = in.parent_id();
  for (int i = 0; i < in.covisible_ids_size(); ++i)
    if (!k.covisibility.emplace(in.covisible_ids(i), in.covisible_weights(i)).second)
      return where + "a covisibility edge twice";
  return "";
}

void to_proto(const MapPointSnapshot& p, v1::MapPoint& out) {
  out.set_id(p.id);
  out.set_first_keyframe_id(p.first_keyframe_id);
  out.set_reference_keyframe_id(p.reference_keyframe_id);
  for (int i = 0; i < 3; ++i) out.add_position(p.position(i));
  for (int i = 0; i < 3; ++i) out.add_normal(p.normal(i));
  out.set_min_distance(p.min_distance);
  out.set_max_distance(p.max_distance);
  out.set_descriptor_bytes(mat_bytes(p.descriptor));
  out.set_visible(p.visible);
  out.set_found(p.found);
  out.set_old_views_without_twin(p.old_views_without_twin);
  for (const auto& [kid, index] : p.observations) {
    out.add_observation_keyframes(kid);
    out.add_observation_keypoints(static_cast<uint32_t>(index));
  }
}

std::string from_proto(const v1::MapPoint& in, MapPointSnapshot& p) {
  const std::string where = "point " + std::to_string(in.id()) + ": ";
  if (in.position_size() != 3 || in.normal_size() != 3) return where + "position or normal is not 3 numbers";
  if (in.descriptor_bytes().size() != kDescriptorBytes) return where + "descriptor is not 32 bytes";
  if (in.observation_keyframes_size() != in.observation_keypoints_size())
    return where + "observation keyframes and keypoints differ in number";
  p.id = in.id();
  p.first_keyframe_id = in.first_keyframe_id();
  p.reference_keyframe_id = in.reference_keyframe_id();
  p.position = Eigen::Vector3d(in.position(0), in.position(1), in.position(2));
  p.normal = Eigen::Vector3d(in.normal(0), in.normal(1), in.normal(2));
  p.min_distance = in.min_distance();
  p.max_distance = in.max_distance();
  p.descriptor = bytes_mat(in.descriptor_bytes(), 1);
  p.visible = in.visible();
  p.found = in.found();
  p.old_views_without_twin = in.old_views_without_twin();  // validate() refuses a negative count
  for (int i = 0; i < in.observation_keyframes_size(); ++i) {
    if (in.observation_keypoints(i) > static_cast<uint32_t>(INT32_MAX)) return where + "an observation index out of range";
    if (!p.observations.emplace(in.observation_keyframes(i), static_cast<int>(in.observation_keypoints(i))).second)
      return where + "two observations by one keyframe";
  }
  return "";
}

}  // namespace

void to_proto(const AtlasSnapshot& a, v1::Atlas& out) {
  v1::Camera& c = *out.mutable_camera();
  c.set_width(a.camera.width);
  c.set_height(a.camera.height);
  c.set_fx(a.camera.fx);
  c.set_fy(a.camera.fy);
  c.set_cx(a.camera.cx);
  c.set_cy(a.camera.cy);
  c.set_k1(a.camera.k1);
  c.set_k2(a.camera.k2);
  c.set_p1(a.camera.p1);
  c.set_p2(a.camera.p2);
  c.set_k3(a.camera.k3);
  c.set_fps(a.camera.fps);
  c.set_rgb(a.camera.rgb);
  v1::FeatureSettings& f = *out.mutable_features();
  f.set_features(a.features.features);
  f.set_levels(a.features.levels);
  f.set_scale_factor(a.features.scale_factor);
  f.set_ini_fast(a.features.ini_fast);
  f.set_min_fast(a.features.min_fast);
  out.set_vocabulary_hash(a.vocabulary_hash);
  out.set_vocabulary_words(a.vocabulary_words);
  for (const MapSnapshot& m : a.maps) {
    v1::Map& pm = *out.add_maps();
    pm.set_id(m.id);
    pm.set_origin_keyframe_id(m.origin_keyframe_id);
    pm.set_coarse_start(m.coarse_start);
    for (const auto& k : m.keyframes) to_proto(k, *pm.add_keyframes());
    for (const auto& p : m.points) to_proto(p, *pm.add_points());
  }
  out.set_active_map_id(a.active_map_id);
  out.set_next_keyframe_id(a.next_keyframe_id);
  out.set_next_point_id(a.next_point_id);
  out.set_written_by("aie");
}

std::string from_proto(const v1::Atlas& in, AtlasSnapshot& a) {
  const v1::Camera& c = in.camera();
  a.camera.width = c.width();
  a.camera.height = c.height();
  a.camera.fx = c.fx();
  a.camera.fy = c.fy();
  a.camera.cx = c.cx();
  a.camera.cy = c.cy();
  a.camera.k1 = c.k1();
  a.camera.k2 = c.k2();
  a.camera.p1 = c.p1();
  a.camera.p2 = c.p2();
  a.camera.k3 = c.k3();
  a.camera.fps = c.fps();
  a.camera.rgb = c.rgb();
  const v1::FeatureSettings& f = in.features();
  a.features = {f.features(), f.levels(), f.scale_factor(), f.ini_fast(), f.min_fast()};
  a.vocabulary_hash = in.vocabulary_hash();
  a.vocabulary_words = in.vocabulary_words();
  a.active_map_id = in.active_map_id();
  a.next_keyframe_id = in.next_keyframe_id();
  a.next_point_id = in.next_point_id();
  a.maps.resize(in.maps_size());
  for (int i = 0; i < in.maps_size(); ++i) {
    const v1::Map& pm = in.maps(i);
    MapSnapshot& m = a.maps[i];
    m.id = pm.id();
    m.origin_keyframe_id = pm.origin_keyframe_id();
    m.coarse_start = pm.coarse_start();
    m.keyframes.resize(pm.keyframes_size());
    for (int k = 0; k < pm.keyframes_size(); ++k)
      if (std::string e = from_proto(pm.keyframes(k), m.keyframes[k]); !e.empty()) return "map " + std::to_string(m.id) + ": " + e;
    m.points.resize(pm.points_size());
    for (int p = 0; p < pm.points_size(); ++p)
      if (std::string e = from_proto(pm.points(p), m.points[p]); !e.empty()) return "map " + std::to_string(m.id) + ": " + e;
  }
  return "";
}

}  // namespace aie::slam::io
