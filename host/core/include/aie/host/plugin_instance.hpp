// RAII host-side handles to plugin instances. Each holds its library, so the
// .so stays loaded while the instance lives. Not thread-safe per instance
// (the ABI's contract): make one instance per thread.
#pragma once

#include <opencv2/core.hpp>

#include "aie/host/plugin_library.hpp"
#include "frame.pb.h"
#include "params.pb.h"
#include "plan.pb.h"

namespace aie::host {

class PluginInstance {
 public:
  PluginInstance(PluginLibraryPtr lib, aie_plugin_kind expected, const aie::v1::ParamSet& params);
  ~PluginInstance();
  PluginInstance(const PluginInstance&) = delete;
  PluginInstance& operator=(const PluginInstance&) = delete;
  PluginInstance(PluginInstance&& o) noexcept;
  PluginInstance& operator=(PluginInstance&& o) noexcept;

  const PluginLibrary& library() const { return *lib_; }
  const std::string& name() const { return lib_->name(); }

 protected:
  // Throws PluginError "<plugin>: <what>: <last_error>" unless st is AIE_OK.
  void check(aie_status st, const char* what) const;
  PluginLibraryPtr lib_;
  aie_instance* inst_ = nullptr;
};

class Classifier : public PluginInstance {
 public:
  Classifier(PluginLibraryPtr lib, const aie::v1::ParamSet& params = {})
      : PluginInstance(std::move(lib), AIE_KIND_CLASSIFIER, params) {}
  aie::v1::ClassifierResult classify(const cv::Mat& bgr);
};

class Enhancer : public PluginInstance {
 public:
  Enhancer(PluginLibraryPtr lib, const aie::v1::ParamSet& params = {})
      : PluginInstance(std::move(lib), AIE_KIND_ENHANCER, params) {}
  // out is (re)allocated with in's size and type by the host.
  aie::v1::EnhancerMetrics enhance(const cv::Mat& in, cv::Mat& out, const aie::v1::ParamSet& overrides = {});
};

class Fusion : public PluginInstance {
 public:
  Fusion(PluginLibraryPtr lib, const aie::v1::ParamSet& params = {})
      : PluginInstance(std::move(lib), AIE_KIND_FUSION, params) {}
  aie::v1::EnhancementPlan plan(const aie::v1::FrameAssessment& assessment);
};

const char* status_name(aie_status st);

}  // namespace aie::host
