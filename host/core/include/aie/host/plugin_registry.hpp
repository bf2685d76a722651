// Finds plugin files and keeps the ones that load. Search order:
//   1. directories given explicitly (--plugin-path, then a mission's plugin_dirs)
//   2. the AIE_PLUGIN_PATH environment variable (':'-separated)
//   3. next to the executable: ../plugins (build tree), ../lib/aie/plugins (install)
//   4. the compiled-in install directory
// Every *.so in those directories is tried. Files that fail to load are kept
// as rejections (with the reason naming the file). A plugin name declared in
// an earlier entry of that order shadows the same name in a later one; two
// files of one entry declaring one name make it ambiguous, and both are refused.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "aie/host/plugin_library.hpp"

namespace aie::host {

struct PluginRejection {
  std::string path;
  std::string reason;
};

class PluginRegistry {
 public:
  struct Options {
    std::vector<std::string> extra_dirs;  // searched first, in order
    bool use_environment = true;          // AIE_PLUGIN_PATH
    bool use_default_dirs = true;         // executable-relative and install dirs
  };

  static PluginRegistry discover(const Options& options);
  static PluginRegistry discover() { return discover(Options{}); }

  // Adds one file (or every *.so of a directory) after discovery.
  void add_path(const std::string& path);

  // The plugin of that name. Throws PluginError listing the available ones,
  // or both files when the name is ambiguous.
  PluginLibraryPtr get(const std::string& name) const;
  // get() plus a check of the kind the caller's slot needs.
  PluginLibraryPtr get(const std::string& name, aie_plugin_kind kind, const std::string& slot) const;
  bool contains(const std::string& name) const { return plugins_.count(name) > 0; }

  std::vector<PluginLibraryPtr> plugins() const;  // in name order
  const std::vector<PluginRejection>& rejections() const { return rejections_; }
  const std::vector<std::string>& searched_dirs() const { return dirs_; }
  std::string available_names() const;

 private:
  void add_file(const std::string& path);
  void add_dir(const std::string& dir);
  std::vector<std::string> dirs_;
  std::map<std::string, PluginLibraryPtr> plugins_;
  std::map<std::string, std::vector<std::string>> ambiguous_;  // name -> files
  std::map<std::string, bool> seen_files_;                   // canonical paths
  std::map<std::string, int> entry_of_;                      // name -> the search entry it was first found in
  int search_entry_ = 0;                                     // add_path calls so far
  std::vector<PluginRejection> rejections_;
};

}  // namespace aie::host
