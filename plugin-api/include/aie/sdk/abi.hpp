// The ABI's acceptance rule (aie/plugin_api.h, "Versioning" and "Threads")
// as code, shared by the host's loader and the SDK's test harness so that a
// plugin's unit test refuses exactly what the host refuses.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "aie/plugin_api.h"

namespace aie::sdk {

// "stateless|parallel_safe", "none" for 0; unknown bits as "0x8".
inline std::string flag_names(uint32_t flags) {
  std::string s;
  auto add = [&](const std::string& name) { s += (s.empty() ? "" : "|") + name; };
  if (flags & AIE_FLAG_STATELESS) add("stateless");
  if (flags & AIE_FLAG_STATEFUL_IN_ORDER) add("stateful_in_order");
  if (flags & AIE_FLAG_PARALLEL_SAFE) add("parallel_safe");
  const uint32_t unknown = flags & ~static_cast<uint32_t>(AIE_FLAGS_KNOWN);
  if (unknown != 0) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%x", static_cast<unsigned>(unknown));
    add(hex);
  }
  return s.empty() ? "none" : s;
}

// How the host runs a plugin of these declared flags: undeclared (0) is
// STATEFUL_IN_ORDER, because nothing says parallelising it is safe.
inline uint32_t effective_flags(uint32_t declared) {
  return declared == 0 ? static_cast<uint32_t>(AIE_FLAG_STATEFUL_IN_ORDER) : declared;
}

inline bool is_stateless(uint32_t declared) { return (effective_flags(declared) & AIE_FLAG_STATELESS) != 0; }

// Reads the table a plugin's entry function returned, as a host of this
// header's ABI does: a table of another major, smaller than ABI 1.0's, of an
// unknown kind, declaring a flag this header does not know or contradictory
// flags, or lacking a required function is refused. On success `copy` holds
// the table with every field beyond the plugin's struct_size zeroed (absent)
// and "" is returned; otherwise the reason, without the file name.
inline std::string read_table(const aie_plugin* t, aie_plugin& copy) {
  copy = aie_plugin{};
  const std::string host = std::to_string(AIE_ABI_MAJOR) + "." + std::to_string(AIE_ABI_MINOR);
  if (t == nullptr) return "plugin refused to serve host ABI version " + std::to_string(AIE_ABI_VERSION);
  if (t->abi_version != AIE_ABI_MAJOR)
    return "plugin ABI version " + std::to_string(t->abi_version) + ", this host speaks ABI version " +
           std::to_string(AIE_ABI_MAJOR) + " (" + host + "); rebuild the plugin against this plugin-api";
  if (t->struct_size < AIE_PLUGIN_SIZE_1_0)
    return "plugin table is " + std::to_string(t->struct_size) + " bytes, smaller than the " +
           std::to_string(AIE_PLUGIN_SIZE_1_0) + " bytes of ABI 1.0, the smallest ABI " + std::to_string(AIE_ABI_MAJOR) +
           " table";
  // Only the fields this header knows, and only those the plugin's table has.
  std::memcpy(&copy, t, t->struct_size < sizeof(aie_plugin) ? t->struct_size : sizeof(aie_plugin));
  if (copy.kind != AIE_KIND_CLASSIFIER && copy.kind != AIE_KIND_ENHANCER && copy.kind != AIE_KIND_FUSION)
    return "plugin declares unknown kind " + std::to_string(copy.kind);
  if (copy.name == nullptr || copy.name[0] == '\0') return "plugin has no name";
  const std::string who = std::string("plugin '") + copy.name + "'";
  const uint32_t unknown = copy.flags & ~static_cast<uint32_t>(AIE_FLAGS_KNOWN);
  if (unknown != 0)
    return who + " declares flags " + flag_names(copy.flags) + " that this host (ABI " + host +
           ") does not know; it was built against a newer plugin-api";
  if ((copy.flags & AIE_FLAG_STATELESS) && (copy.flags & AIE_FLAG_STATEFUL_IN_ORDER))
    return who + " declares itself both stateless and stateful_in_order";
  if ((copy.flags & AIE_FLAG_PARALLEL_SAFE) && !(copy.flags & AIE_FLAG_STATELESS))
    return who + " declares parallel_safe without stateless";
  if (!copy.describe || !copy.create || !copy.destroy || !copy.last_error)
    return "plugin table lacks describe/create/destroy/last_error";
  const bool has_call = (copy.kind == AIE_KIND_CLASSIFIER && copy.classify) ||
                        (copy.kind == AIE_KIND_ENHANCER && copy.enhance) || (copy.kind == AIE_KIND_FUSION && copy.plan);
  if (!has_call) {
    const char* kind = copy.kind == AIE_KIND_CLASSIFIER ? "classifier" : copy.kind == AIE_KIND_ENHANCER ? "enhancer" : "fusion";
    return std::string(kind) + " " + who + " lacks its processing function";
  }
  return "";
}

}  // namespace aie::sdk
