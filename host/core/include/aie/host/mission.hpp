// Mission files: Protobuf text format (aie.v1.MissionConfig), parsed with
// locations so every error reads "file:line:column: field: problem".
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "aie/host/plugin_registry.hpp"
#include "mission.pb.h"

namespace aie::host {

struct MissionError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Location {
  int line = 0;    // 1-based; 0 = unknown
  int column = 0;  // 1-based
};

struct Mission {
  std::string path;  // the file as given
  std::string dir;   // its directory, for relative paths
  aie::v1::MissionConfig config;
  // Where fields were written, by a dotted path such as "enhancers[1].params.params[0]".
  std::map<std::string, Location> locations;

  bool adaptive() const { return config.has_classifier() || config.has_fusion(); }
  std::string camera_path() const;               // resolved, "" when not set
  std::vector<std::string> plugin_dirs() const;  // resolved
  // "file:line:col: " for a field path (falls back to the nearest parent).
  std::string where(const std::string& field_path) const;
};

// Reads a mission file, or a mission name looked up in config/missions
// (source tree, then install). Throws MissionError with file:line:column.
Mission load_mission(const std::string& path_or_name);
Mission parse_mission(const std::string& text, const std::string& path);

// The mission files found for a name (`default` -> .../config/missions/default.pbtxt).
std::string resolve_mission_path(const std::string& path_or_name);

// Checks the mission against the plugins that exist: every plugin found and
// of the right kind, every parameter known to its plugin and in range, the
// SLAM settings sane. Throws MissionError naming the file, line and field.
void validate_mission(const Mission& mission, const PluginRegistry& registry);

// Validates parameters against a plugin's declared ones; throws MissionError
// located at the offending entry of `field` (e.g. "enhancers[1].params").
void validate_params(const Mission& mission, const PluginLibrary& lib, const aie::v1::ParamSet& params,
                     const std::string& field);

}  // namespace aie::host
