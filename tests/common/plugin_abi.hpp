// A built plugin driven through its C ABI, for the tests of that plugin. The
// host's loader (aie::host::PluginLibrary) opens and validates the .so; the
// calls here return each status and the plugin's message instead of throwing
// as the host's instances do, so that a test can assert how a plugin refuses.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include <opencv2/core.hpp>

#include "aie/host/plugin_library.hpp"
#include "frame.pb.h"
#include "params.pb.h"

namespace aie::test {

// build/plugins/<name>.so, loaded once per test process.
inline aie::host::PluginLibraryPtr built_plugin(const std::string& name) {
  static std::map<std::string, aie::host::PluginLibraryPtr> loaded;
  aie::host::PluginLibraryPtr& lib = loaded[name];
  if (!lib) lib = aie::host::PluginLibrary::load(std::string(AIE_PLUGIN_DIR) + "/" + name + ".so");
  return lib;
}

struct CreateResult {
  aie_status status = AIE_ERR_INTERNAL;
  std::string error;  // the plugin's message when status is not AIE_OK
};

struct EnhanceResult {
  aie_status status = AIE_ERR_INTERNAL;
  std::string error;
  cv::Mat image;
  std::map<std::string, double> metrics;
};

// One instance of a plugin. A create the plugin refuses leaves it empty
// (ok() false) with the status and message in created().
class AbiInstance {
 public:
  explicit AbiInstance(aie::host::PluginLibraryPtr lib, const aie::v1::ParamSet& params = {})
      : lib_(std::move(lib)) {
    const std::string bytes = params.SerializeAsString();
    char message[1024] = {0};
    created_.status = table().create(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), &instance_,
                                     message, sizeof message);
    created_.error = message;
    if (created_.status != AIE_OK && instance_ != nullptr) {
      table().destroy(instance_);
      instance_ = nullptr;
    }
  }
  ~AbiInstance() {
    if (instance_ != nullptr) table().destroy(instance_);
  }
  AbiInstance(const AbiInstance&) = delete;
  AbiInstance& operator=(const AbiInstance&) = delete;

  // The create status of `params`, and the plugin's message in `error`.
  static aie_status try_create(const aie::host::PluginLibraryPtr& lib, const aie::v1::ParamSet& params,
                               std::string* error) {
    const AbiInstance instance(lib, params);
    if (error != nullptr) *error = instance.created().error;
    return instance.created().status;
  }

  bool ok() const { return instance_ != nullptr; }
  const CreateResult& created() const { return created_; }

  // in may be any type cv::Mat can view as an aie_image (8UC1/3/4, 16UC1), or empty.
  EnhanceResult enhance(const cv::Mat& in, const aie::v1::ParamSet& overrides = {}) {
    EnhanceResult r;
    const aie_image in_view = view(in);
    r.image = in.empty() ? cv::Mat() : cv::Mat(in.size(), in.type(), cv::Scalar::all(0));
    aie_image out_view = in.empty() ? in_view : view(r.image);
    const std::string ov = overrides.SerializeAsString();
    aie_blob metrics{};
    r.status = table().enhance(live(), &in_view, &out_view, reinterpret_cast<const uint8_t*>(ov.data()), ov.size(),
                               &metrics);
    r.error = table().last_error(instance_);
    if (r.status == AIE_OK) {
      aie::v1::EnhancerMetrics m;
      if (!m.ParseFromArray(metrics.data, static_cast<int>(metrics.size)))
        throw std::runtime_error(lib_->name() + ": enhance returned metrics that do not parse");
      for (const auto& v : m.values()) r.metrics[v.name()] = v.value();
    }
    return r;
  }

  // Throws when the plugin refuses the image.
  aie::v1::ClassifierResult classify(const cv::Mat& bgr) {
    const aie_image in_view = view(bgr);
    aie_blob blob{};
    if (table().classify(live(), &in_view, &blob) != AIE_OK)
      throw std::runtime_error(lib_->name() + ": classify failed: " + table().last_error(instance_));
    aie::v1::ClassifierResult r;
    if (!r.ParseFromArray(blob.data, static_cast<int>(blob.size)))
      throw std::runtime_error(lib_->name() + ": classify returned a result that does not parse");
    return r;
  }

 private:
  const aie_plugin& table() const { return lib_->table(); }
  aie_instance* live() const {
    if (instance_ == nullptr) throw std::logic_error(lib_->name() + ": no instance (create: " + created_.error + ")");
    return instance_;
  }
  // Also views an empty or unusual Mat, which a plugin must refuse itself.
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

  aie::host::PluginLibraryPtr lib_;
  aie_instance* instance_ = nullptr;
  CreateResult created_;
};

// Parameter sets. Integers may be given as whole numbers to params().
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
inline aie::v1::ParamSet params_with(std::initializer_list<aie::v1::Param> list) {
  aie::v1::ParamSet ps;
  for (const auto& p : list) *ps.add_params() = p;
  return ps;
}
inline aie::v1::Param text(const std::string& name, const std::string& v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_text(v);
  return p;
}
inline aie::v1::Param integer(const std::string& name, int64_t v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_integer(v);
  return p;
}
inline aie::v1::Param number(const std::string& name, double v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_number(v);
  return p;
}

}  // namespace aie::test
