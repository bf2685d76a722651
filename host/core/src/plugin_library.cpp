#include "aie/host/plugin_library.hpp"

#include <dlfcn.h>

#include <fstream>

#include <boost/dll/shared_library_load_mode.hpp>
#include <boost/filesystem.hpp>

namespace aie::host {

const char* kind_name(aie_plugin_kind kind) {
  switch (kind) {
    case AIE_KIND_CLASSIFIER: return "classifier";
    case AIE_KIND_ENHANCER: return "enhancer";
    case AIE_KIND_FUSION: return "fusion";
  }
  return "unknown";
}

std::string a_kind(aie_plugin_kind kind) {
  return std::string(kind == AIE_KIND_ENHANCER ? "an " : "a ") + kind_name(kind);
}

const char* kind_name(aie::v1::PluginKind kind) {
  return kind_name(static_cast<aie_plugin_kind>(kind));
}

namespace {

// ELF files start with 0x7f 'E' 'L' 'F'; anything else is refused before
// dlopen, whose messages for text files are cryptic.
bool looks_like_elf(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char magic[4] = {0, 0, 0, 0};
  f.read(magic, 4);
  return f.gcount() == 4 && magic[0] == 0x7f && magic[1] == 'E' && magic[2] == 'L' && magic[3] == 'F';
}

}  // namespace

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
  const aie_plugin* t = entry(AIE_ABI_VERSION);
  if (t == nullptr)
    throw PluginError(path + ": plugin refused to serve host ABI version " + std::to_string(AIE_ABI_VERSION));
  if (t->abi_version != AIE_ABI_VERSION)
    throw PluginError(path + ": plugin ABI version " + std::to_string(t->abi_version) +
                      ", this host speaks ABI version " + std::to_string(AIE_ABI_VERSION) +
                      "; rebuild the plugin against this plugin-api");
  if (t->struct_size < sizeof(aie_plugin))
    throw PluginError(path + ": plugin table is " + std::to_string(t->struct_size) + " bytes, ABI " +
                      std::to_string(AIE_ABI_VERSION) + " needs " + std::to_string(sizeof(aie_plugin)));
  if (t->kind != AIE_KIND_CLASSIFIER && t->kind != AIE_KIND_ENHANCER && t->kind != AIE_KIND_FUSION)
    throw PluginError(path + ": plugin declares unknown kind " + std::to_string(static_cast<int>(t->kind)));
  if (t->name == nullptr || t->name[0] == '\0') throw PluginError(path + ": plugin has no name");
  if (!t->describe || !t->create || !t->destroy || !t->last_error)
    throw PluginError(path + ": plugin table lacks describe/create/destroy/last_error");
  const bool has_call = (t->kind == AIE_KIND_CLASSIFIER && t->classify) ||
                        (t->kind == AIE_KIND_ENHANCER && t->enhance) || (t->kind == AIE_KIND_FUSION && t->plan);
  if (!has_call)
    throw PluginError(path + ": " + kind_name(t->kind) + " plugin '" + t->name + "' lacks its processing function");

  aie_blob blob{nullptr, 0};
  if (t->describe(&blob) != AIE_OK || !lib->descriptor_.ParseFromArray(blob.data, static_cast<int>(blob.size)))
    throw PluginError(path + ": plugin '" + t->name + "' returned no valid descriptor");
  if (lib->descriptor_.name() != t->name)
    throw PluginError(path + ": descriptor names '" + lib->descriptor_.name() + "' but the table names '" +
                      t->name + "'");
  lib->descriptor_.set_kind(static_cast<aie::v1::PluginKind>(t->kind));
  if (lib->descriptor_.version().empty() && t->version) lib->descriptor_.set_version(t->version);
  if (lib->descriptor_.description().empty() && t->description) lib->descriptor_.set_description(t->description);
  lib->table_ = t;
  return lib;
}

}  // namespace aie::host
