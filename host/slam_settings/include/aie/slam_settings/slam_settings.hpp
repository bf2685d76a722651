// A mission's slam { } (aie.v1.SlamSettings) onto the SLAM core's
// aie::slam::Config: one table holds every key, the Config field it sets and
// the values it accepts; config/README.md documents the same keys.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "aie/slam/config.hpp"
#include "mission.pb.h"

namespace aie::slam_settings {

// A slam { } value the SLAM cannot take.
struct Problem {
  std::string field;    // "slam.init_min_matches", the path Mission::where() locates
  std::string message;  // "slam.init_min_matches = 3 is outside [8, 100000]"
};

// The first problem among the keys that are set (each against its range,
// then the keys that bound one another); nullopt when there is none.
std::optional<Problem> check(const aie::v1::SlamSettings& settings);

// Sets the Config field of every key that is set; unset keys leave `config`
// as it is (the core's defaults, or what the camera file set).
void apply(const aie::v1::SlamSettings& settings, aie::slam::Config& config);

// Every key, in the table's order.
std::vector<std::string> keys();

}  // namespace aie::slam_settings
