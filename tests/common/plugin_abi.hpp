// A built plugin driven through its C ABI, for the tests of that plugin. The
// host's loader (aie::host::PluginLibrary) finds and validates the .so; the
// calls go through the SDK's test harness (aie/sdk/testing.hpp) and return
// each status and the plugin's message instead of throwing as the host's
// instances do, so that a test can assert how a plugin refuses.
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
#include "aie/sdk/testing.hpp"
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

// One instance of a plugin, driven by the SDK's test harness
// (aie/sdk/testing.hpp), the one plugin authors use. A create the plugin
// refuses leaves it empty (ok() false) with the status and message in
// created().
class AbiInstance {
 public:
  explicit AbiInstance(const aie::host::PluginLibraryPtr& lib, const aie::v1::ParamSet& params = {})
      : name_(lib->name()), plugin_(harness(lib->path())), instance_(plugin_->instance(params)) {
    created_.status = instance_.status();
    created_.error = instance_.error();
  }

  // The create status of `params`, and the plugin's message in `error`.
  static aie_status try_create(const aie::host::PluginLibraryPtr& lib, const aie::v1::ParamSet& params,
                               std::string* error) {
    const AbiInstance instance(lib, params);
    if (error != nullptr) *error = instance.created().error;
    return instance.created().status;
  }

  bool ok() const { return instance_.ok(); }
  const CreateResult& created() const { return created_; }

  // in may be any type cv::Mat can view as an aie_image (8UC1/3/4, 16UC1), or empty.
  EnhanceResult enhance(const cv::Mat& in, const aie::v1::ParamSet& overrides = {}) {
    live();
    auto r = instance_.enhance(in, overrides);
    if (r.status == AIE_ERR_INTERNAL && r.error.rfind("enhance returned metrics", 0) == 0)
      throw std::runtime_error(name_ + ": " + r.error);
    return EnhanceResult{r.status, r.error, r.image, r.metrics};
  }

  // Throws when the plugin refuses the image.
  aie::v1::ClassifierResult classify(const cv::Mat& bgr) {
    live();
    auto r = instance_.classify(bgr);
    if (r.status != AIE_OK) throw std::runtime_error(name_ + ": classify failed: " + r.error);
    return r.result;
  }

 private:
  // One harness load per file and test process.
  static std::shared_ptr<const aie::sdk::testing::Plugin> harness(const std::string& path) {
    static std::map<std::string, std::shared_ptr<const aie::sdk::testing::Plugin>> loaded;
    auto& p = loaded[path];
    if (!p) p = std::make_shared<const aie::sdk::testing::Plugin>(path);
    if (!p->ok()) throw std::runtime_error(p->error());
    return p;
  }
  void live() const {
    if (!instance_.ok()) throw std::logic_error(name_ + ": no instance (create: " + created_.error + ")");
  }

  std::string name_;
  std::shared_ptr<const aie::sdk::testing::Plugin> plugin_;
  aie::sdk::testing::Instance instance_;
  CreateResult created_;
};

// Parameter sets, built by the SDK harness's helpers so that tests and plugin
// authors make them one way. Integers may be given as whole numbers to params().
using aie::sdk::testing::integer;
using aie::sdk::testing::number;
using aie::sdk::testing::text;
inline aie::v1::ParamSet params(std::initializer_list<std::pair<std::string, double>> numbers) {
  return aie::sdk::testing::params(numbers);
}
inline aie::v1::ParamSet& with_flag(aie::v1::ParamSet& ps, const std::string& name, bool value) {
  *ps.add_params() = aie::sdk::testing::flag(name, value);
  return ps;
}
inline aie::v1::ParamSet params_with(std::initializer_list<aie::v1::Param> list) {
  return aie::sdk::testing::params(list);
}

}  // namespace aie::test
