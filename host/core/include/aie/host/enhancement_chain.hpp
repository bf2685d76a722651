// The adaptive front end of one mission, frame by frame:
//   classifier -> assessment (label + brightness + UISM) -> fusion plan ->
//   enhancers run in the plan's serial / parallel order -> enhanced frame.
// A mission without classifier and fusion runs its fixed plan (empty plan =
// baseline). Parallel branches run on their own threads. How a plugin is
// instantiated follows its flags (aie/plugin_api.h, "Threads"): a stateless
// enhancer gets one instance per branch; a stateful one (or one that
// declares nothing) has one instance that sees every frame in order, and a
// parallel group that uses it in two branches runs them one after the other.
// Every call gets the frame's index, timestamp and the run's id.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "aie/host/mission.hpp"
#include "aie/host/plugin_instance.hpp"
#include "frame.pb.h"
#include "plan.pb.h"

namespace aie::host {

struct StepReport {
  std::string plugin;
  aie::v1::ParamSet overrides;  // what the plan changed for this frame
  aie::v1::EnhancerMetrics metrics;
  double ms = 0;
};

struct FrameEnhancement {
  cv::Mat image;  // the frame SLAM gets (BGR); the input itself when nothing ran
  std::string label;  // classifier label, "" without a classifier
  aie::v1::ClassifierResult classification;
  aie::v1::FrameAssessment assessment;
  aie::v1::EnhancementPlan plan;
  std::string chain;  // "none", "clahe_sub", "dcp_uti>clahe_sub", "[dcp_uti|clahe_sub]"
  std::vector<StepReport> steps;
  double classify_ms = 0, assess_ms = 0, plan_ms = 0, enhance_ms = 0, total_ms = 0;
  bool failed = false;  // a plugin failed: image is the unenhanced input
  std::string error;
};

// The frame as the chain's plugins get it, 8-bit BGR (the frame itself when
// it is BGR); throws PluginError naming frame `index` for an empty frame or
// another type, so that the in-process and the isolated chain accept the same.
cv::Mat frame_as_bgr(const cv::Mat& frame, uint64_t index);

// One line for logs: "dcp_uti>clahe_sub", "[a|b]", "none".
std::string describe_plan(const aie::v1::EnhancementPlan& plan);

class EnhancementChain {
 public:
  struct Options {
    bool strict = false;  // a plugin failure on a frame throws instead of passing the frame through
    uint64_t run_id = 0;  // the run's id the plugins see; 0: the next of this process's run numbers
  };
  // Creates every plugin instance the mission needs; throws MissionError or
  // PluginError (validate_mission first for located messages).
  EnhancementChain(const Mission& mission, const PluginRegistry& registry, Options options);
  EnhancementChain(const Mission& mission, const PluginRegistry& registry)
      : EnhancementChain(mission, registry, Options{}) {}
  ~EnhancementChain();

  // bgr: 8-bit BGR (gray is converted). Never throws for a plugin failure
  // unless strict (then the PluginError names the frame): the result says
  // failed and why. Frames are expected in increasing index: an index that
  // does not increase starts a new run (a new run id), so that a stateful
  // plugin never sees its frames go back.
  FrameEnhancement process(const cv::Mat& frame, uint64_t index, double timestamp);

  bool adaptive() const { return static_cast<bool>(classifier_); }
  uint64_t run_id() const { return frame_.run_id; }

 private:
  // The instance slot of a plugin in a branch: the branch for a stateless
  // plugin, 0 (its one instance) otherwise.
  int slot_of(const std::string& plugin, int branch) const;
  Enhancer& enhancer(const std::string& plugin, int slot);
  void run_step(const aie::v1::Step& step, int slot, const cv::Mat& in, cv::Mat& out, StepReport& report);
  cv::Mat run_plan(const aie::v1::EnhancementPlan& plan, const cv::Mat& in, FrameEnhancement& result);

  Options options_;
  FrameContext frame_;     // the frame being processed
  bool any_frame_ = false;  // frame_ holds a processed frame's index
  const PluginRegistry& registry_;
  std::map<std::string, aie::v1::ParamSet> base_params_;  // enhancer -> mission parameters
  std::unique_ptr<Classifier> classifier_;
  std::unique_ptr<Fusion> fusion_;
  aie::v1::EnhancementPlan fixed_plan_;
  std::map<std::pair<std::string, int>, std::unique_ptr<Enhancer>> enhancers_;
};

// Per-pixel fusion of parallel branches (weights are normalised; all-zero
// weights mean equal weights).
cv::Mat fuse_branches(const std::vector<cv::Mat>& images, const std::vector<double>& weights,
                      aie::v1::FusionMethod method);

}  // namespace aie::host
