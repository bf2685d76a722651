// RAII host-side handles to plugin instances. Each holds its library, so the
// .so stays loaded while the instance lives. Not thread-safe per instance
// (the ABI's contract): make one instance per thread.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "aie/host/plugin_library.hpp"
#include "frame.pb.h"
#include "params.pb.h"
#include "plan.pb.h"

namespace aie::host {

// The frame a call is about (aie_frame_context). A plugin of ABI 1.0, or a
// call given no frame, gets the 1.0 call without it.
struct FrameContext {
  uint64_t index = 0;
  double timestamp = 0;  // seconds
  uint64_t run_id = 1;   // never 0
};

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
  aie::v1::ClassifierResult classify(const cv::Mat& bgr, const FrameContext* frame = nullptr);
};

class Enhancer : public PluginInstance {
 public:
  Enhancer(PluginLibraryPtr lib, const aie::v1::ParamSet& params = {})
      : PluginInstance(std::move(lib), AIE_KIND_ENHANCER, params) {}
  // out is (re)allocated with in's size and type by the host. Throws
  // PluginError when the plugin fails or changes the output view it was
  // given (its size, format or memory).
  aie::v1::EnhancerMetrics enhance(const cv::Mat& in, cv::Mat& out, const aie::v1::ParamSet& overrides = {},
                                   const FrameContext* frame = nullptr);
};

class Fusion : public PluginInstance {
 public:
  Fusion(PluginLibraryPtr lib, const aie::v1::ParamSet& params = {})
      : PluginInstance(std::move(lib), AIE_KIND_FUSION, params) {}
  aie::v1::EnhancementPlan plan(const aie::v1::FrameAssessment& assessment, const FrameContext* frame = nullptr);
};

const char* status_name(aie_status st);

}  // namespace aie::host
