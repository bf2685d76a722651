// Finds plugin files and keeps the ones that load. Search order:
//   1. directories given explicitly (--plugin-path, then a mission's plugin_dirs)
//   2. the AIE_PLUGIN_PATH environment variable (':'-separated)
//   3. next to the executable: ../plugins (build tree), ../lib/aie/plugins (install)
//   4. the compiled-in install directory
// Every *.so in those directories is read, but not in this process: a
// scanning subprocess (the aie-plugin-host executable, as GStreamer's plugin
// scanner) loads the file and sends its descriptor back, so a plugin whose
// initialiser throws, crashes, exits or hangs is a rejection naming the file
// instead of the end of the host. Results are cached by path, size and mtime
// (plugin_cache_file()). A plugin is loaded (dlopen) in this process only when
// get() asks for it by name. Files that fail to scan are kept as rejections
// (with the reason naming the file). A plugin name declared in an earlier
// entry of that order shadows the same name in a later one; two files of one
// entry declaring one name make it ambiguous, and both are refused.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "aie/host/plugin_library.hpp"

namespace aie::host {

struct PluginRejection {
  std::string path;
  std::string reason;
};

// A plugin as the scanner read it, not loaded in this process.
struct PluginEntry {
  std::string path;  // canonical
  aie::v1::PluginDescriptor descriptor;  // kind, version and description filled in from the table
  const std::string& name() const { return descriptor.name(); }
  aie_plugin_kind kind() const { return static_cast<aie_plugin_kind>(descriptor.kind()); }
};

class PluginRegistry {
 public:
  struct Options {
    std::vector<std::string> extra_dirs;  // searched first, in order
    bool use_environment = true;          // AIE_PLUGIN_PATH
    bool use_default_dirs = true;         // executable-relative and install dirs
  };
  // Apart from Options, whose callers initialise it as an aggregate.
  struct ScanOptions {
    // The scan cache; unset: plugin_cache_file(); "": no cache.
    std::optional<std::string> cache_file;
    double timeout_s = 10;  // a file whose scan takes longer is refused
  };

  static PluginRegistry discover(const Options& options, const ScanOptions& scan);
  static PluginRegistry discover(const Options& options) { return discover(options, ScanOptions{}); }
  static PluginRegistry discover() { return discover(Options{}); }

  // Adds one file (or every *.so of a directory) after discovery.
  void add_path(const std::string& path);

  // The plugin of that name, loaded in this process on the first request.
  // Throws PluginError listing the available ones, or both files when the
  // name is ambiguous, or naming the file when it does not load.
  PluginLibraryPtr get(const std::string& name) const;
  // get() plus a check of the kind the caller's slot needs.
  PluginLibraryPtr get(const std::string& name, aie_plugin_kind kind, const std::string& slot) const;
  bool contains(const std::string& name) const { return entries_.count(name) > 0; }
  // The scanned plugin of that name without loading it; null if there is none.
  const PluginEntry* entry(const std::string& name) const;

  // Every plugin found, as scanned (nothing is loaded), in name order.
  std::vector<PluginEntry> entries() const;
  // Every plugin found, each loaded in this process, in name order.
  std::vector<PluginLibraryPtr> plugins() const;
  const std::vector<PluginRejection>& rejections() const { return rejections_; }
  const std::vector<std::string>& searched_dirs() const { return dirs_; }
  std::string available_names() const;
  // The plugin files loaded in this process so far (canonical paths).
  std::vector<std::string> loaded_paths() const;

 private:
  void add_file(const std::string& path);
  void add_dir(const std::string& dir);
  void save_cache() const;
  ScanOptions scan_options_;
  std::vector<std::string> dirs_;
  std::map<std::string, PluginEntry> entries_;
  std::map<std::string, std::vector<std::string>> ambiguous_;  // name -> files
  std::map<std::string, bool> seen_files_;                   // canonical paths
  std::map<std::string, int> entry_of_;                      // name -> the search entry it was first found in
  int search_entry_ = 0;                                     // add_path calls so far
  std::vector<PluginRejection> rejections_;
  std::string cache_file_;  // "" without a cache
  std::map<std::string, std::string> cache_;  // canonical path -> cache line
  bool cache_dirty_ = false;
  // Loaded libraries, filled by the const get(); behind a lock for the chain's branch threads.
  mutable std::map<std::string, PluginLibraryPtr> loaded_;
  mutable std::unique_ptr<std::mutex> load_mutex_ = std::make_unique<std::mutex>();
};

// The scan cache: $AIE_PLUGIN_CACHE if set ("" for none), else
// $XDG_CACHE_HOME/aie/plugins.cache, else ~/.cache/aie/plugins.cache.
std::string plugin_cache_file();

// The scanning subprocess's executable: $AIE_PLUGIN_SCANNER if set, else
// aie-plugin-host next to the running executable or in ../libexec/aie; ""
// when there is none (the scan then runs in a forked child of this process).
std::string plugin_host_executable();

// What the scanning subprocess does: loads path and writes "ok\n<descriptor
// as hex>" or "refused\n<reason>" to fd. Returns the exit status to use.
int scan_plugin_to_fd(int fd, const std::string& path);

// "SIGSEGV", "SIGABRT", ... or "signal N": how a child process that a plugin
// killed is named in the messages of the scan and of the isolated chain.
std::string signal_name(int sig);

}  // namespace aie::host
