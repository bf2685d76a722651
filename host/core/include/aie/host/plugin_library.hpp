// One loaded plugin file: the shared library, its validated ABI table and
// its parsed descriptor. Instances (plugin_instance.hpp) hold a shared_ptr
// to it, so the library stays loaded while any instance lives.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include <boost/dll/shared_library.hpp>

#include "aie/plugin_api.h"
#include "plugin.pb.h"

namespace aie::host {

// Any failure to load or use a plugin; the message names the file or plugin.
struct PluginError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

const char* kind_name(aie_plugin_kind kind);
const char* kind_name(aie::v1::PluginKind kind);
std::string a_kind(aie_plugin_kind kind);  // "an enhancer", "a classifier"

class PluginLibrary {
 public:
  // Loads and validates a plugin file. Throws PluginError naming `path` when
  // the file is missing, not a shared library, lacks the entry symbol, speaks
  // another ABI, or has a malformed table or descriptor.
  static std::shared_ptr<const PluginLibrary> load(const std::string& path);

  const std::string& path() const { return path_; }
  const std::string& name() const { return descriptor_.name(); }
  aie_plugin_kind kind() const { return table_->kind; }
  const aie::v1::PluginDescriptor& descriptor() const { return descriptor_; }
  const aie_plugin& table() const { return *table_; }

 private:
  PluginLibrary() = default;
  std::string path_;
  boost::dll::shared_library library_;
  const aie_plugin* table_ = nullptr;
  aie::v1::PluginDescriptor descriptor_;
};

using PluginLibraryPtr = std::shared_ptr<const PluginLibrary>;

}  // namespace aie::host
