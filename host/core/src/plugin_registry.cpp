#include "aie/host/plugin_registry.hpp"

#include <algorithm>
#include <cstdlib>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/filesystem.hpp>

#ifndef AIE_INSTALL_PLUGIN_DIR
#define AIE_INSTALL_PLUGIN_DIR ""
#endif

namespace fs = boost::filesystem;

namespace aie::host {

namespace {

std::vector<std::string> split_path_list(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t end = s.find(':', start);
    const std::string part = s.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!part.empty()) out.push_back(part);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

// Names the plugins that this project builds, so a mission naming one that is
// missing here can say it is not built rather than merely unknown.
bool is_builtin_name(const std::string& name) {
  static const char* builtin[] = {"aquavisnet", "clahe_sub", "dcp_uti", "fusion"};
  return std::find(std::begin(builtin), std::end(builtin), name) != std::end(builtin);
}

}  // namespace

PluginRegistry PluginRegistry::discover(const Options& options) {
  PluginRegistry r;
  std::vector<std::string> dirs = options.extra_dirs;
  if (options.use_environment) {
    if (const char* env = std::getenv("AIE_PLUGIN_PATH")) {
      for (auto& d : split_path_list(env)) dirs.push_back(d);
    }
  }
  if (options.use_default_dirs) {
    boost::system::error_code ec;
    const fs::path exe_dir = boost::dll::program_location(ec).parent_path();
    if (!ec) {
      dirs.push_back((exe_dir / ".." / "plugins").lexically_normal().string());
      dirs.push_back((exe_dir / ".." / "lib" / "aie" / "plugins").lexically_normal().string());
    }
    if (std::string(AIE_INSTALL_PLUGIN_DIR).size() > 0) dirs.push_back(AIE_INSTALL_PLUGIN_DIR);
  }
  for (const auto& d : dirs) r.add_path(d);
  return r;
}

void PluginRegistry::add_path(const std::string& path) {
  ++search_entry_;
  boost::system::error_code ec;
  if (fs::is_directory(path, ec)) {
    add_dir(path);
  } else if (fs::exists(path, ec)) {
    add_file(path);
  } else {
    dirs_.push_back(path + " (missing)");
  }
}

void PluginRegistry::add_dir(const std::string& dir) {
  boost::system::error_code ec;
  const std::string canon = fs::canonical(dir, ec).string();
  if (std::find(dirs_.begin(), dirs_.end(), canon) != dirs_.end()) return;
  dirs_.push_back(canon);
  std::vector<std::string> files;
  for (fs::directory_iterator it(canon, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() == ".so") files.push_back(it->path().string());
  }
  std::sort(files.begin(), files.end());  // deterministic order
  for (const auto& f : files) add_file(f);
}

void PluginRegistry::add_file(const std::string& path) {
  boost::system::error_code ec;
  const std::string canon = fs::exists(path, ec) ? fs::canonical(path, ec).string() : path;
  if (seen_files_.count(canon)) return;
  seen_files_[canon] = true;
  PluginLibraryPtr lib;
  try {
    lib = PluginLibrary::load(canon);
  } catch (const std::exception& e) {
    rejections_.push_back({canon, e.what()});
    return;
  }
  const std::string& name = lib->name();
  // A copy in a later search entry is shadowed by the earlier one, as
  // --plugin-path's "searched before" promises; two in one entry are ambiguous.
  if (auto first = entry_of_.find(name); first != entry_of_.end() && first->second < search_entry_) {
    const auto kept = plugins_.find(name);
    rejections_.push_back({canon, "shadowed by plugin '" + name + "' " +
                                      (kept != plugins_.end() ? "in " + kept->second->path() + ", " : "") +
                                      "earlier in the search path"});
    return;
  }
  entry_of_.emplace(name, search_entry_);
  if (ambiguous_.count(name)) {
    ambiguous_[name].push_back(canon);
    rejections_.push_back({canon, "another file also declares plugin '" + name + "'"});
    return;
  }
  auto it = plugins_.find(name);
  if (it != plugins_.end()) {
    ambiguous_[name] = {it->second->path(), canon};
    rejections_.push_back({it->second->path(), "two plugins named '" + name + "': " + it->second->path() +
                                                   " and " + canon + "; remove one"});
    rejections_.push_back({canon, "two plugins named '" + name + "': " + it->second->path() + " and " + canon +
                                      "; remove one"});
    plugins_.erase(it);
    return;
  }
  plugins_[name] = lib;
}

std::string PluginRegistry::available_names() const {
  std::string s;
  for (const auto& kv : plugins_) s += (s.empty() ? "" : ", ") + kv.first;
  return s.empty() ? "none" : s;
}

PluginLibraryPtr PluginRegistry::get(const std::string& name) const {
  auto it = plugins_.find(name);
  if (it != plugins_.end()) return it->second;
  auto amb = ambiguous_.find(name);
  if (amb != ambiguous_.end()) {
    std::string files;
    for (const auto& f : amb->second) files += (files.empty() ? "" : ", ") + f;
    throw PluginError("plugin '" + name + "' is ambiguous: declared by " + files + "; remove all but one");
  }
  std::string msg = "plugin '" + name + "' not found";
  if (is_builtin_name(name)) msg += " (it is part of this project but is not built or installed here)";
  for (const auto& rj : rejections_) {
    if (fs::path(rj.path).stem().string() == name) msg += "; " + rj.path + " was refused: " + rj.reason;
  }
  msg += "; available: " + available_names();
  std::string where;
  for (const auto& d : dirs_) where += (where.empty() ? "" : ", ") + d;
  msg += "; searched: " + (where.empty() ? std::string("nothing") : where);
  throw PluginError(msg);
}

PluginLibraryPtr PluginRegistry::get(const std::string& name, aie_plugin_kind kind, const std::string& slot) const {
  auto lib = get(name);
  if (lib->kind() != kind)
    throw PluginError("plugin '" + name + "' (" + lib->path() + ") is " + a_kind(lib->kind()) +
                      ", but it is used as the " + slot + ", which needs " + a_kind(kind));
  return lib;
}

std::vector<PluginLibraryPtr> PluginRegistry::plugins() const {
  std::vector<PluginLibraryPtr> out;
  for (const auto& kv : plugins_) out.push_back(kv.second);
  return out;
}

}  // namespace aie::host
