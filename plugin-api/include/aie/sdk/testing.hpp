// A test harness for one plugin in isolation: load its .so by the host's
// rule (aie/sdk/abi.hpp), create instances from parameter sets, feed images,
// assessments and frames through the C ABI, and read back each call's status
// and message instead of an exception, so that a test can assert what the
// plugin refuses as well as what it returns.
//
//   aie::sdk::testing::Plugin plugin(PLUGIN_FILE);
//   ASSERT_TRUE(plugin.ok()) << plugin.error();
//   auto inst = plugin.instance(aie::sdk::testing::params({{"strength", 0.5}}));
//   ASSERT_TRUE(inst.ok()) << inst.error();
//   auto r = inst.enhance(image, {}, aie::sdk::testing::frame(3, 0.15));
//   EXPECT_EQ(r.status, AIE_OK) << r.error;   // r.image, r.metrics
//
// It checks what the host checks after every call (an unchanged output
// view, payloads that parse) and reports a breach in the result's `error`
// with AIE_ERR_INTERNAL. Host services are offered: log lines land in
// Plugin::log(). POSIX only (dlopen); link ${CMAKE_DL_LIBS}.
#pragma once

#include <dlfcn.h>

#include <chrono>
#include <cstdint>
#include <initializer_list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "aie/plugin_api.h"
#include "aie/sdk/abi.hpp"
#include "frame.pb.h"
#include "params.pb.h"
#include "plan.pb.h"
#include "plugin.pb.h"

namespace aie::sdk::testing {

// A frame context for a call (run_id never 0).
inline aie_frame_context frame(uint64_t index, double timestamp = 0, uint64_t run_id = 1) {
  aie_frame_context c{};
  c.struct_size = sizeof c;
  c.frame_index = index;
  c.timestamp = timestamp;
  c.run_id = run_id;
  return c;
}

// Parameter sets: numbers, and single parameters of every type to combine.
inline aie::v1::Param number(const std::string& name, double v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_number(v);
  return p;
}
inline aie::v1::Param integer(const std::string& name, int64_t v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_integer(v);
  return p;
}
inline aie::v1::Param flag(const std::string& name, bool v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_flag(v);
  return p;
}
inline aie::v1::Param text(const std::string& name, const std::string& v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_text(v);
  return p;
}
inline aie::v1::ParamSet params(std::initializer_list<aie::v1::Param> list) {
  aie::v1::ParamSet ps;
  for (const auto& p : list) *ps.add_params() = p;
  return ps;
}
inline aie::v1::ParamSet params(std::initializer_list<std::pair<std::string, double>> numbers) {
  aie::v1::ParamSet ps;
  for (const auto& [name, value] : numbers) *ps.add_params() = number(name, value);
  return ps;
}

// A view of any cv::Mat, also an empty or unusual one, which a plugin must
// refuse itself (the host's own view refuses them before the call).
inline aie_image view(const cv::Mat& m) {
  aie_image v{};
  v.width = m.cols;
  v.height = m.rows;
  v.stride = m.empty() ? 0 : m.step[0];
  v.channels = m.empty() ? 3 : m.channels();
  v.data = m.data;
  switch (m.type()) {
    case CV_8UC1: v.format = AIE_PIXEL_GRAY8; break;
    case CV_8UC4: v.format = AIE_PIXEL_BGRA8; break;
    case CV_16UC1: v.format = AIE_PIXEL_GRAY16; break;
    default: v.format = AIE_PIXEL_BGR8; break;
  }
  return v;
}

struct LogLine {
  int32_t level;
  std::string message;
};

struct EnhanceResult {
  aie_status status = AIE_ERR_INTERNAL;
  std::string error;  // the plugin's message, or the contract it broke
  cv::Mat image;
  std::map<std::string, double> metrics;
};

struct ClassifyResult {
  aie_status status = AIE_ERR_INTERNAL;
  std::string error;
  aie::v1::ClassifierResult result;
};

struct PlanResult {
  aie_status status = AIE_ERR_INTERNAL;
  std::string error;
  aie::v1::EnhancementPlan plan;
};

namespace detail {

// The loaded library and what the harness offers it as the host; shared by
// the Plugin and every Instance, so the library outlives its instances.
struct Library {
  void* handle = nullptr;
  std::string path;
  aie_plugin table{};
  aie_host_services services{};
  std::mutex log_mutex;
  std::vector<LogLine> log;
  ~Library() {
    if (handle != nullptr) dlclose(handle);
  }
  static void log_line(void* self, int32_t level, const char* message) {
    auto* lib = static_cast<Library*>(self);
    std::lock_guard<std::mutex> lock(lib->log_mutex);
    lib->log.push_back({level, message ? message : ""});
  }
  static uint64_t now_ns(void*) {
    return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::steady_clock::now().time_since_epoch())
                                     .count());
  }
};

}  // namespace detail

// One instance. A create the plugin refused leaves it empty: ok() false,
// status() and error() say why.
class Instance {
 public:
  bool ok() const { return instance_ != nullptr; }
  aie_status status() const { return status_; }
  const std::string& error() const { return error_; }

  // overrides: this call's parameter overrides; frame: nullptr for the 1.0
  // call (what a host that passes no frame calls).
  EnhanceResult enhance(const cv::Mat& in, const aie::v1::ParamSet& overrides = {},
                        std::optional<aie_frame_context> frame = std::nullopt) {
    EnhanceResult r;
    if (!usable(r.status, r.error)) return r;
    const aie_plugin& t = lib_->table;
    const aie_image in_view = view(in);
    r.image = in.empty() ? cv::Mat() : cv::Mat(in.size(), in.type(), cv::Scalar::all(0));
    aie_image out_view = in.empty() ? in_view : view(r.image);
    const aie_image given = out_view;
    const std::string ov = overrides.SerializeAsString();
    const auto* ov_data = reinterpret_cast<const uint8_t*>(ov.data());
    aie_blob blob{nullptr, 0};
    if (frame && t.enhance_frame) {
      r.status = t.enhance_frame(instance_, &*frame, &in_view, &out_view, ov_data, ov.size(), &blob);
    } else if (t.enhance) {
      r.status = t.enhance(instance_, &in_view, &out_view, ov_data, ov.size(), &blob);
    } else {
      r.status = AIE_ERR_NOT_SUPPORTED;
    }
    if (r.status != AIE_OK) {
      r.error = message();
      return r;
    }
    if (out_view.data != given.data || out_view.width != given.width || out_view.height != given.height ||
        out_view.stride != given.stride || out_view.format != given.format || out_view.channels != given.channels)
      return breach(r, "enhance changed the output view the host gave it");
    aie::v1::EnhancerMetrics m;
    if (blob.size > 0 && !m.ParseFromArray(blob.data, static_cast<int>(blob.size)))
      return breach(r, "enhance returned metrics that are not an aie.v1.EnhancerMetrics");
    for (const auto& v : m.values()) r.metrics[v.name()] = v.value();
    return r;
  }

  ClassifyResult classify(const cv::Mat& in, std::optional<aie_frame_context> frame = std::nullopt) {
    ClassifyResult r;
    if (!usable(r.status, r.error)) return r;
    const aie_plugin& t = lib_->table;
    const aie_image in_view = view(in);
    aie_blob blob{nullptr, 0};
    if (frame && t.classify_frame) r.status = t.classify_frame(instance_, &*frame, &in_view, &blob);
    else if (t.classify) r.status = t.classify(instance_, &in_view, &blob);
    else r.status = AIE_ERR_NOT_SUPPORTED;
    if (r.status != AIE_OK) {
      r.error = message();
      return r;
    }
    if (!r.result.ParseFromArray(blob.data, static_cast<int>(blob.size)))
      return breach(r, "classify returned a result that is not an aie.v1.ClassifierResult");
    return r;
  }

  PlanResult plan(const aie::v1::FrameAssessment& assessment, std::optional<aie_frame_context> frame = std::nullopt) {
    PlanResult r;
    if (!usable(r.status, r.error)) return r;
    const aie_plugin& t = lib_->table;
    const std::string bytes = assessment.SerializeAsString();
    const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
    aie_blob blob{nullptr, 0};
    if (frame && t.plan_frame) r.status = t.plan_frame(instance_, &*frame, data, bytes.size(), &blob);
    else if (t.plan) r.status = t.plan(instance_, data, bytes.size(), &blob);
    else r.status = AIE_ERR_NOT_SUPPORTED;
    if (r.status != AIE_OK) {
      r.error = message();
      return r;
    }
    if (!r.plan.ParseFromArray(blob.data, static_cast<int>(blob.size)))
      return breach(r, "plan returned a plan that is not an aie.v1.EnhancementPlan");
    return r;
  }

  ~Instance() {
    if (instance_ != nullptr) lib_->table.destroy(instance_);
  }
  Instance(Instance&& o) noexcept
      : lib_(std::move(o.lib_)), instance_(o.instance_), status_(o.status_), error_(std::move(o.error_)) {
    o.instance_ = nullptr;
  }
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;
  Instance& operator=(Instance&&) = delete;

 private:
  friend class Plugin;
  Instance(std::shared_ptr<detail::Library> lib, const aie::v1::ParamSet& params, bool with_host)
      : lib_(std::move(lib)) {
    if (!lib_) {
      status_ = AIE_ERR_INVALID_ARGUMENT;
      error_ = "no plugin loaded";
      return;
    }
    const aie_plugin& t = lib_->table;
    const std::string bytes = params.SerializeAsString();
    const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
    char message[1024] = {0};
    status_ = with_host && t.create_with_host
                  ? t.create_with_host(data, bytes.size(), &lib_->services, &instance_, message, sizeof message)
                  : t.create(data, bytes.size(), &instance_, message, sizeof message);
    error_ = message;
    if (status_ != AIE_OK && instance_ != nullptr) {
      t.destroy(instance_);
      instance_ = nullptr;
    }
    if (status_ == AIE_OK && instance_ == nullptr) {
      status_ = AIE_ERR_INTERNAL;
      error_ = "create returned AIE_OK without an instance";
    }
  }
  bool usable(aie_status& status, std::string& error) const {
    if (instance_ != nullptr) return true;
    status = AIE_ERR_INVALID_ARGUMENT;
    error = "no instance (create: " + error_ + ")";
    return false;
  }
  std::string message() const {
    const char* m = lib_->table.last_error(instance_);
    return m ? m : "";
  }
  template <class R>
  static R& breach(R& r, const std::string& what) {
    r.status = AIE_ERR_INTERNAL;
    r.error = what;
    return r;
  }

  std::shared_ptr<detail::Library> lib_;
  aie_instance* instance_ = nullptr;
  aie_status status_ = AIE_ERR_INTERNAL;
  std::string error_;
};

// A plugin file, loaded as the host loads it. ok() is false when the file
// would be refused by the host; error() then says why, naming the file.
class Plugin {
 public:
  explicit Plugin(const std::string& path) {
    auto lib = std::make_shared<detail::Library>();
    lib->path = path;
    lib->handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (lib->handle == nullptr) {
      const char* e = dlerror();
      error_ = path + ": " + (e ? e : "cannot be loaded");
      return;
    }
    auto entry = reinterpret_cast<aie_plugin_entry_fn>(dlsym(lib->handle, AIE_PLUGIN_ENTRY_SYMBOL));
    if (entry == nullptr) {
      error_ = path + ": not an AIE plugin: no '" AIE_PLUGIN_ENTRY_SYMBOL "' symbol";
      return;
    }
    const std::string refused = read_table(entry(AIE_ABI_VERSION), lib->table);
    if (!refused.empty()) {
      error_ = path + ": " + refused;
      return;
    }
    aie_blob blob{nullptr, 0};
    if (lib->table.describe(&blob) != AIE_OK || !descriptor_.ParseFromArray(blob.data, static_cast<int>(blob.size))) {
      error_ = path + ": returned no valid descriptor";
      return;
    }
    lib->services.struct_size = sizeof(aie_host_services);
    lib->services.abi_major = AIE_ABI_MAJOR;
    lib->services.abi_minor = AIE_ABI_MINOR;
    lib->services.host_data = lib.get();
    lib->services.log = &detail::Library::log_line;
    lib->services.monotonic_ns = &detail::Library::now_ns;
    lib_ = std::move(lib);
  }

  bool ok() const { return lib_ != nullptr; }
  const std::string& error() const { return error_; }
  // The table as the host reads it (fields past the plugin's size are 0).
  const aie_plugin& table() const { return lib_->table; }
  const aie::v1::PluginDescriptor& descriptor() const { return descriptor_; }

  // with_host = false creates it as a 1.0 host would (plain create, no services).
  Instance instance(const aie::v1::ParamSet& params = {}, bool with_host = true) const {
    return Instance(lib_, params, with_host);
  }
  // The status and message of creating an instance from `params`.
  std::pair<aie_status, std::string> try_create(const aie::v1::ParamSet& params) const {
    const Instance i = instance(params);
    return {i.status(), i.error()};
  }

  // Every line the plugin's instances logged through the host services.
  std::vector<LogLine> log() const {
    if (!lib_) return {};
    std::lock_guard<std::mutex> lock(lib_->log_mutex);
    return lib_->log;
  }

 private:
  std::shared_ptr<detail::Library> lib_;
  std::string error_;
  aie::v1::PluginDescriptor descriptor_;
};

}  // namespace aie::sdk::testing
