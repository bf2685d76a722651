#include "aie/slam_settings/slam_settings.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>

#include "aie/camera/orbslam_settings.hpp"

namespace pb = google::protobuf;
using aie::slam::Config;

namespace aie::slam_settings {

namespace {

using ConfigField =
    std::variant<int Config::*, double Config::*, bool Config::*, uint64_t Config::*, std::string Config::*>;

constexpr double kAny = std::numeric_limits<double>::infinity();

struct Key {
  const char* name;    // the field of aie.v1.SlamSettings
  ConfigField field;   // what it sets
  double min = -kAny;  // inclusive range of a number
  double max = kAny;
  bool negated = false;  // a bool that sets the field to its opposite
};

const aie::camera::OrbSettingLimits& orb = aie::camera::kOrbSettingLimits;  // as for ORBextractor.* keys

// The ranges keep within what aie::slam::System accepts.
const Key kKeys[] = {
    {"features", &Config::features, double(orb.min_features), double(orb.max_features)},
    {"pyramid_levels", &Config::levels, double(orb.min_levels), double(orb.max_levels)},
    {"scale_factor", &Config::scale_factor, orb.min_scale_factor, orb.max_scale_factor},
    {"ini_fast_threshold", &Config::ini_fast, double(orb.min_fast), double(orb.max_fast)},
    {"min_fast_threshold", &Config::min_fast, double(orb.min_fast), double(orb.max_fast)},
    {"init_feature_factor", &Config::init_feature_factor, 1, 8},
    {"init_min_parallax_deg", &Config::init_min_parallax_deg, 0.1, 10},
    {"init_min_parallax_deg_enhanced", &Config::init_min_parallax_deg_enhanced, 0.1, 10},
    {"final_ba_iterations", &Config::final_ba_iterations, 0, 200},
    {"final_ba_max_keyframes", &Config::final_ba_max_keyframes, 3, 1000000},
    {"coarse_start_parallax_power", &Config::coarse_start_parallax_power, 0, 4},
    {"init_all_levels_fallback", &Config::init_all_levels_fallback},
    {"pose_frames_before_init", &Config::pose_frames_before_init},
    {"init_min_features", &Config::init_min_features, 8, 100000},
    {"init_min_matches", &Config::init_min_matches, 8, 100000},
    {"init_ransac_iterations", &Config::init_ransac_iterations, 1, 100000},
    {"init_min_triangulated", &Config::init_min_triangulated, 8, 100000},
    {"init_max_window_s", &Config::init_max_window_s, 0.05, 60},
    {"min_tracked_inliers", &Config::min_tracked_inliers, 10, 100000},
    {"max_frames_between_keyframes", &Config::max_frames_between_keyframes, 0, 100000},
    {"keyframe_tracked_ratio", &Config::keyframe_tracked_ratio, 0.01, 1},
    {"busy_frames_after_keyframe", &Config::busy_frames_after_keyframe, 0, 1000},
    {"keyframe_covered_ratio", &Config::keyframe_covered_ratio, 0, 1},
    {"busy_keyframe_queue", &Config::busy_keyframe_queue, 0, 100},
    {"revisit_keyframes", &Config::revisit_keyframes, 0, 1000},
    {"revisit_distance", &Config::revisit_distance, 0.01, 100},
    {"revisit_max_angle_deg", &Config::revisit_max_angle_deg, 1, 89},
    {"local_ba_iterations", &Config::local_ba_iterations, 0, 1000},
    {"local_ba_window", &Config::local_ba_window, 1, 1000},
    {"relocalisation_window_s", &Config::relocalisation_window_s, 0, 60},
    {"relocalisation_min_inliers", &Config::relocalisation_min_inliers, 10, 100000},
    {"vocabulary", &Config::vocabulary},
    {"loop_closing", &Config::loop_closing},
    {"map_merging", &Config::map_merging},
    {"loop_global_ba", &Config::loop_global_ba},
    {"detect_map_collapse", &Config::detect_map_collapse},
    {"live_camera", &Config::wait_for_local_mapping, -kAny, kAny, true},
    {"threaded_mapping", &Config::threaded},
    {"deterministic", &Config::deterministic},
    {"seed", &Config::seed},
};

const pb::FieldDescriptor& field_of(const Key& key) {
  const auto* f = aie::v1::SlamSettings::descriptor()->FindFieldByName(key.name);
  if (f == nullptr) throw std::logic_error(std::string("slam settings: no field ") + key.name);
  return *f;
}

// A set key's value as a number; NaN for a bool or a string (no range).
double number_of(const aie::v1::SlamSettings& s, const pb::FieldDescriptor& f) {
  const pb::Reflection& r = *s.GetReflection();
  switch (f.cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32: return r.GetInt32(s, &f);
    case pb::FieldDescriptor::CPPTYPE_UINT64: return static_cast<double>(r.GetUInt64(s, &f));
    case pb::FieldDescriptor::CPPTYPE_DOUBLE: return r.GetDouble(s, &f);
    default: return NAN;
  }
}

// The protobuf type of a key that sets a Config field of type T.
template <typename T>
constexpr pb::FieldDescriptor::CppType cpp_type_of() {
  if constexpr (std::is_same_v<T, bool>) return pb::FieldDescriptor::CPPTYPE_BOOL;
  if constexpr (std::is_same_v<T, uint64_t>) return pb::FieldDescriptor::CPPTYPE_UINT64;
  if constexpr (std::is_same_v<T, int>) return pb::FieldDescriptor::CPPTYPE_INT32;
  if constexpr (std::is_same_v<T, std::string>) return pb::FieldDescriptor::CPPTYPE_STRING;
  return pb::FieldDescriptor::CPPTYPE_DOUBLE;
}

std::string text_of(const aie::v1::SlamSettings& s, const pb::FieldDescriptor& f) {
  std::ostringstream o;
  if (f.cpp_type() == pb::FieldDescriptor::CPPTYPE_INT32)
    o << s.GetReflection()->GetInt32(s, &f);
  else
    o << std::setprecision(12) << number_of(s, f);  // as written: -1000000, not -1e+06
  return o.str();
}

// A file key: empty means the core's own choice; a named file must be a
// readable regular file, since the core refuses to start without it.
std::optional<Problem> check_file(const Key& key, const std::string& path) {
  if (path.empty()) return std::nullopt;
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  const char* why = !std::filesystem::exists(status)          ? "no such file: "
                    : !std::filesystem::is_regular_file(status) ? "not a file: "
                    : !std::ifstream(path)                      ? "cannot read: "
                                                                : nullptr;
  if (why == nullptr) return std::nullopt;
  return Problem{std::string("slam.") + key.name, std::string("slam.") + key.name + ": " + why + path};
}

}  // namespace

std::optional<Problem> check(const aie::v1::SlamSettings& s) {
  const pb::Reflection& r = *s.GetReflection();
  for (const Key& key : kKeys) {
    const auto& f = field_of(key);
    if (!r.HasField(s, &f) || f.cpp_type() == pb::FieldDescriptor::CPPTYPE_BOOL) continue;
    if (f.cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING) {
      if (const auto problem = check_file(key, r.GetString(s, &f))) return problem;
      continue;
    }
    const double v = number_of(s, f);
    if (!(v >= key.min && v <= key.max)) {  // NaN too
      std::ostringstream o;
      o << "slam." << key.name << " = " << text_of(s, f) << " is outside [" << key.min << ", " << key.max << "]";
      return Problem{std::string("slam.") + key.name, o.str()};
    }
  }
  if (s.has_ini_fast_threshold() && s.has_min_fast_threshold() && s.min_fast_threshold() > s.ini_fast_threshold())
    return Problem{"slam.min_fast_threshold", "slam.min_fast_threshold must not exceed slam.ini_fast_threshold"};
  Config c;
  apply(s, c);
  if (c.init_min_features < c.init_min_matches) {
    std::ostringstream o;
    o << "slam.init_min_features (" << c.init_min_features << ") must not be below slam.init_min_matches ("
      << c.init_min_matches << "): a frame needs at least as many keypoints as matches to start";
    return Problem{s.has_init_min_matches() ? "slam.init_min_matches" : "slam.init_min_features", o.str()};
  }
  return std::nullopt;
}

void apply(const aie::v1::SlamSettings& s, Config& c) {
  const pb::Reflection& r = *s.GetReflection();
  for (const Key& key : kKeys) {
    const auto& f = field_of(key);
    if (!r.HasField(s, &f)) continue;
    std::visit(
        [&](auto member) {
          using T = std::remove_reference_t<decltype(c.*member)>;
          if (f.cpp_type() != cpp_type_of<T>())
            throw std::logic_error(std::string("slam settings: ") + key.name + " and its Config field differ in type");
          if constexpr (std::is_same_v<T, bool>)
            c.*member = r.GetBool(s, &f) != key.negated;
          else if constexpr (std::is_same_v<T, uint64_t>)
            c.*member = r.GetUInt64(s, &f);
          else if constexpr (std::is_same_v<T, int>)
            c.*member = r.GetInt32(s, &f);
          else if constexpr (std::is_same_v<T, std::string>)
            c.*member = r.GetString(s, &f);
          else
            c.*member = r.GetDouble(s, &f);
        },
        key.field);
  }
}

std::vector<std::string> keys() {
  std::vector<std::string> out;
  for (const Key& key : kKeys) out.emplace_back(key.name);
  return out;
}

}  // namespace aie::slam_settings
