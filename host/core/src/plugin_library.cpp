#include "aie/host/plugin_library.hpp"

#include <dlfcn.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <mutex>

#include <boost/dll/shared_library_load_mode.hpp>
#include <boost/filesystem.hpp>

#include "aie/sdk/abi.hpp"

namespace aie::host {

const char* kind_name(aie_plugin_kind kind) {
  switch (kind) {
    case AIE_KIND_CLASSIFIER: return "classifier";
    case AIE_KIND_ENHANCER: return "enhancer";
    case AIE_KIND_FUSION: return "fusion";
    default: return "unknown";
  }
}

std::string a_kind(aie_plugin_kind kind) {
  return std::string(kind == AIE_KIND_ENHANCER ? "an " : "a ") + kind_name(kind);
}

const char* kind_name(aie::v1::PluginKind kind) {
  return kind_name(static_cast<aie_plugin_kind>(kind));
}

namespace {

// The plugin log: one level and one sink for every plugin, behind one lock
// (plugins of parallel branches log from several threads).
struct PluginLog {
  std::mutex mutex;
  int32_t level = AIE_LOG_WARN;  // AIE_LOG_ERROR + 1 is off
  PluginLogSink sink;
};

PluginLog& plugin_log() {
  static PluginLog log;
  return log;
}

const char* level_name(int32_t level) {
  switch (level) {
    case AIE_LOG_TRACE: return "trace";
    case AIE_LOG_DEBUG: return "debug";
    case AIE_LOG_INFO: return "info";
    case AIE_LOG_WARN: return "warn";
    case AIE_LOG_ERROR: return "error";
    default: return "?";
  }
}

void log_from_plugin(void* host_data, int32_t level, const char* message) {
  const auto* lib = static_cast<const PluginLibrary*>(host_data);
  if (lib == nullptr || message == nullptr) return;
  // A level past error is an error: a plugin's bad level must not hide its line.
  if (level < AIE_LOG_TRACE) level = AIE_LOG_TRACE;
  if (level > AIE_LOG_ERROR) level = AIE_LOG_ERROR;
  PluginLog& log = plugin_log();
  std::lock_guard<std::mutex> lock(log.mutex);
  if (level < log.level) return;
  if (log.sink) {
    log.sink(level, lib->name(), message);
  } else {
    std::cerr << "[plugin " << lib->name() << "] " << level_name(level) << ": " << message << '\n';
  }
}

uint64_t monotonic_ns(void*) {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
          .count());
}

// ELF files start with 0x7f 'E' 'L' 'F'; anything else is refused before
// dlopen, whose messages for text files are cryptic.
bool looks_like_elf(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char magic[4] = {0, 0, 0, 0};
  f.read(magic, 4);
  return f.gcount() == 4 && magic[0] == 0x7f && magic[1] == 'E' && magic[2] == 'L' && magic[3] == 'F';
}

}  // namespace

bool set_plugin_log_level(const std::string& level) {
  static const std::pair<const char*, int32_t> levels[] = {
      {"trace", AIE_LOG_TRACE}, {"debug", AIE_LOG_DEBUG}, {"info", AIE_LOG_INFO},
      {"warn", AIE_LOG_WARN},   {"error", AIE_LOG_ERROR}, {"off", AIE_LOG_ERROR + 1}};
  for (const auto& [name, value] : levels) {
    if (level != name) continue;
    PluginLog& log = plugin_log();
    std::lock_guard<std::mutex> lock(log.mutex);
    log.level = value;
    return true;
  }
  return false;
}

void set_plugin_log_sink(PluginLogSink sink) {
  PluginLog& log = plugin_log();
  std::lock_guard<std::mutex> lock(log.mutex);
  log.sink = std::move(sink);
}

uint32_t PluginLibrary::flags() const { return aie::sdk::effective_flags(table_.flags); }
bool PluginLibrary::stateless() const { return aie::sdk::is_stateless(table_.flags); }

std::shared_ptr<const PluginLibrary> PluginLibrary::load(const std::string& path) {
  namespace fs = boost::filesystem;
  boost::system::error_code ec;
  if (!fs::exists(path, ec)) throw PluginError(path + ": plugin file does not exist");
  if (!fs::is_regular_file(path, ec)) throw PluginError(path + ": not a regular file");
  if (!looks_like_elf(path)) throw PluginError(path + ": not a shared library (no ELF header)");

  auto lib = std::shared_ptr<PluginLibrary>(new PluginLibrary());
  lib->path_ = path;
  // rtld_now: an unresolved symbol fails here, not at the first frame.
  lib->library_.load(path, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local, ec);
  if (ec) {
    // Boost reports errno ("Bad file descriptor"); the dynamic loader's own
    // message (an undefined symbol, a missing dependency) is what helps.
    std::string why = ec.message();
    if (void* h = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL)) {
      ::dlclose(h);
    } else if (const char* e = ::dlerror()) {
      why = e;
    }
    throw PluginError(path + ": cannot load shared library: " + why);
  }
  if (!lib->library_.has(AIE_PLUGIN_ENTRY_SYMBOL))
    throw PluginError(path + ": not an AIE plugin: no '" AIE_PLUGIN_ENTRY_SYMBOL "' symbol");

  auto entry = lib->library_.get<const aie_plugin*(uint32_t)>(AIE_PLUGIN_ENTRY_SYMBOL);
  const std::string refused = aie::sdk::read_table(entry(AIE_ABI_VERSION), lib->table_);
  if (!refused.empty()) throw PluginError(path + ": " + refused);
  const aie_plugin* t = &lib->table_;

  aie_blob blob{nullptr, 0};
  if (t->describe(&blob) != AIE_OK || !lib->descriptor_.ParseFromArray(blob.data, static_cast<int>(blob.size)))
    throw PluginError(path + ": plugin '" + t->name + "' returned no valid descriptor");
  if (lib->descriptor_.name() != t->name)
    throw PluginError(path + ": descriptor names '" + lib->descriptor_.name() + "' but the table names '" +
                      t->name + "'");
  lib->descriptor_.set_kind(static_cast<aie::v1::PluginKind>(t->kind));
  if (lib->descriptor_.version().empty() && t->version) lib->descriptor_.set_version(t->version);
  if (lib->descriptor_.description().empty() && t->description) lib->descriptor_.set_description(t->description);
  auto& services = lib->services_;
  services.struct_size = sizeof(aie_host_services);
  services.abi_major = AIE_ABI_MAJOR;
  services.abi_minor = AIE_ABI_MINOR;
  services.host_data = lib.get();
  services.log = &log_from_plugin;
  services.monotonic_ns = &monotonic_ns;
  return lib;
}

}  // namespace aie::host
