// Loads an enhancer plugin the way a user of the plugin would: dlopen the
// .so, resolve aie_plugin_entry, and drive create / enhance / destroy through
// the C ABI with serialized Protobuf payloads. Test-only helper.
#pragma once

#include <dlfcn.h>

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include <opencv2/core.hpp>

#include "aie/plugin_api.h"
#include "params.pb.h"
#include "plugin.pb.h"
#include "frame.pb.h"

namespace aie::test {

inline std::string plugin_path(const std::string& name) {
  return std::string(AIE_PLUGIN_DIR) + "/" + name + ".so";
}

class LoadedPlugin {
 public:
  explicit LoadedPlugin(const std::string& path) {
    handle_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle_ == nullptr) throw std::runtime_error("dlopen " + path + ": " + dlerror());
    auto entry = reinterpret_cast<aie_plugin_entry_fn>(dlsym(handle_, AIE_PLUGIN_ENTRY_SYMBOL));
    if (entry == nullptr) throw std::runtime_error(path + ": no symbol " AIE_PLUGIN_ENTRY_SYMBOL);
    api_ = entry(AIE_ABI_VERSION);
    if (api_ == nullptr) throw std::runtime_error(path + ": entry refused ABI version 1");
  }
  ~LoadedPlugin() {
    if (handle_ != nullptr) dlclose(handle_);
  }
  LoadedPlugin(const LoadedPlugin&) = delete;
  LoadedPlugin& operator=(const LoadedPlugin&) = delete;

  const aie_plugin& api() const { return *api_; }

  aie::v1::PluginDescriptor descriptor() const {
    aie_blob blob{};
    if (api_->describe(&blob) != AIE_OK) throw std::runtime_error("describe failed");
    aie::v1::PluginDescriptor d;
    if (!d.ParseFromArray(blob.data, static_cast<int>(blob.size)))
      throw std::runtime_error("descriptor does not parse");
    return d;
  }

 private:
  void* handle_ = nullptr;
  const aie_plugin* api_ = nullptr;
};

// A ParamSet from name/number pairs (integers may be given as whole numbers).
inline aie::v1::ParamSet params(std::initializer_list<std::pair<std::string, double>> numbers) {
  aie::v1::ParamSet ps;
  for (const auto& [name, value] : numbers) {
    auto* p = ps.add_params();
    p->set_name(name);
    p->set_number(value);
  }
  return ps;
}

inline aie::v1::ParamSet& with_flag(aie::v1::ParamSet& ps, const std::string& name, bool value) {
  auto* p = ps.add_params();
  p->set_name(name);
  p->set_flag(value);
  return ps;
}

struct EnhanceResult {
  aie_status status = AIE_ERR_INTERNAL;
  std::string error;
  cv::Mat image;
  std::map<std::string, double> metrics;
};

class Instance {
 public:
  // Returns the create status; on failure `error` holds the plugin's message.
  static aie_status try_create(const LoadedPlugin& plugin, const aie::v1::ParamSet& ps,
                               std::string* error) {
    const std::string bytes = ps.SerializeAsString();
    aie_instance* inst = nullptr;
    char msg[1024] = {0};
    const aie_status st = plugin.api().create(reinterpret_cast<const uint8_t*>(bytes.data()),
                                              bytes.size(), &inst, msg, sizeof msg);
    if (inst != nullptr) plugin.api().destroy(inst);
    if (error != nullptr) *error = msg;
    return st;
  }

  Instance(const LoadedPlugin& plugin, const aie::v1::ParamSet& ps = {}) : api_(&plugin.api()) {
    const std::string bytes = ps.SerializeAsString();
    char msg[1024] = {0};
    const aie_status st = api_->create(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(),
                                       &inst_, msg, sizeof msg);
    if (st != AIE_OK) throw std::runtime_error(std::string("create failed: ") + msg);
  }
  ~Instance() {
    if (inst_ != nullptr) api_->destroy(inst_);
  }
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  // in may be any type cv::Mat can view as an aie_image (8UC1/3/4, 16UC1) or empty.
  EnhanceResult enhance(const cv::Mat& in, const aie::v1::ParamSet& overrides = {}) {
    EnhanceResult r;
    aie_image vin = view(in);
    r.image = in.empty() ? cv::Mat() : cv::Mat(in.size(), in.type(), cv::Scalar::all(0));
    aie_image vout = in.empty() ? vin : view(r.image);
    const std::string ov = overrides.SerializeAsString();
    aie_blob metrics{};
    r.status = api_->enhance(inst_, &vin, &vout, reinterpret_cast<const uint8_t*>(ov.data()), ov.size(),
                             &metrics);
    r.error = api_->last_error(inst_);
    if (r.status == AIE_OK) {
      aie::v1::EnhancerMetrics m;
      if (!m.ParseFromArray(metrics.data, static_cast<int>(metrics.size)))
        throw std::runtime_error("metrics do not parse");
      for (const auto& v : m.values()) r.metrics[v.name()] = v.value();
    }
    return r;
  }

 private:
  static aie_image view(const cv::Mat& m) {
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

  const aie_plugin* api_;
  aie_instance* inst_ = nullptr;
};

}  // namespace aie::test
