// One loaded plugin file: the shared library, its validated ABI table and
// its parsed descriptor. Instances (plugin_instance.hpp) hold a shared_ptr
// to it, so the library stays loaded while any instance lives.
#pragma once

#include <cstdint>
#include <functional>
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

// The host's log for plugin lines (aie_host_services.log): each line goes
// to stderr as "[plugin NAME] line", lines under the level are dropped. The
// level is one of trace, debug, info, warn (the default), error, off;
// set_plugin_log_level returns false for another name and changes nothing.
bool set_plugin_log_level(const std::string& level);
// Receives the lines that pass the level instead of stderr (empty: stderr
// again); calls are serialised.
using PluginLogSink = std::function<void(int32_t level, const std::string& plugin, const std::string& line)>;
void set_plugin_log_sink(PluginLogSink sink);

class PluginLibrary {
 public:
  // Loads and validates a plugin file (aie::sdk::read_table: the ABI's
  // rule). Throws PluginError naming `path` when the file is missing, not a
  // shared library, lacks the entry symbol, speaks another major ABI, has a
  // table smaller than ABI 1.0's, unknown or contradictory flags, or a
  // malformed table or descriptor.
  static std::shared_ptr<const PluginLibrary> load(const std::string& path);

  const std::string& path() const { return path_; }
  const std::string& name() const { return descriptor_.name(); }
  aie_plugin_kind kind() const { return table_.kind; }
  const aie::v1::PluginDescriptor& descriptor() const { return descriptor_; }
  // The plugin's table as this host reads it: fields beyond the plugin's
  // struct_size are 0 / NULL.
  const aie_plugin& table() const { return table_; }
  uint32_t table_size() const { return table_.struct_size; }
  uint32_t abi_minor() const { return table_.abi_minor; }  // 0 for an ABI 1.0 table
  uint32_t declared_flags() const { return table_.flags; }
  // How the host runs it: undeclared flags are stateful in order.
  uint32_t flags() const;
  bool stateless() const;
  // What create_with_host receives; valid while this library lives.
  const aie_host_services& host_services() const { return services_; }

 private:
  PluginLibrary() = default;
  std::string path_;
  boost::dll::shared_library library_;
  aie_plugin table_{};
  aie_host_services services_{};
  aie::v1::PluginDescriptor descriptor_;
};

using PluginLibraryPtr = std::shared_ptr<const PluginLibrary>;

}  // namespace aie::host
