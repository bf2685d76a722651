#include "aie/host/enhancement_chain.hpp"

#include <atomic>
#include <chrono>
#include <future>

#include <opencv2/imgproc.hpp>

#include "aie/metrics/metrics.hpp"
#include "aie/sdk/params.hpp"

namespace aie::host {

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Run ids are this process's run numbers: distinct for every chain, and the
// same from one deterministic run to the next.
uint64_t next_run_id() {
  static std::atomic<uint64_t> last{0};
  return ++last;
}

std::string describe_steps(const google::protobuf::RepeatedPtrField<aie::v1::Step>& steps) {
  std::string s;
  for (const auto& st : steps) s += (s.empty() ? "" : ">") + st.plugin();
  return s.empty() ? "none" : s;
}

}  // namespace

cv::Mat frame_as_bgr(const cv::Mat& frame, uint64_t index) {
  if (frame.empty()) throw PluginError("frame " + std::to_string(index) + " is empty");
  cv::Mat bgr;
  if (frame.type() == CV_8UC3) {
    bgr = frame;
  } else if (frame.type() == CV_8UC1) {
    cv::cvtColor(frame, bgr, cv::COLOR_GRAY2BGR);
  } else if (frame.type() == CV_8UC4) {
    cv::cvtColor(frame, bgr, cv::COLOR_BGRA2BGR);
  } else {
    throw PluginError("frame " + std::to_string(index) + ": only 8-bit gray, BGR or BGRA frames are supported");
  }
  return bgr;
}

std::string describe_plan(const aie::v1::EnhancementPlan& plan) {
  std::string s;
  for (const auto& stage : plan.stages()) {
    std::string part;
    if (stage.has_step()) {
      part = stage.step().plugin();
    } else if (stage.has_parallel()) {
      part = "[";
      for (int b = 0; b < stage.parallel().branches_size(); ++b)
        part += (b ? "|" : "") + describe_steps(stage.parallel().branches(b).steps());
      part += "]";
    }
    s += (s.empty() ? "" : ">") + part;
  }
  return s.empty() ? "none" : s;
}

cv::Mat fuse_branches(const std::vector<cv::Mat>& images, const std::vector<double>& weights,
                      aie::v1::FusionMethod method) {
  CV_Assert(!images.empty() && images.size() == weights.size());
  double total = 0;
  for (double w : weights) total += w;
  std::vector<double> w(weights.size(), 1.0 / weights.size());
  if (total > 0)
    for (size_t i = 0; i < w.size(); ++i) w[i] = weights[i] / total;

  std::vector<cv::Mat> maps(images.size());
  if (method == aie::v1::MAX_CONTRAST) {
    // Soft per-pixel weights from local contrast (|Laplacian| of luminance),
    // as in exposure fusion: each pixel leans to the branch showing more detail.
    cv::Mat sum;
    for (size_t i = 0; i < images.size(); ++i) {
      cv::Mat gray, lap;
      cv::cvtColor(images[i], gray, cv::COLOR_BGR2GRAY);
      cv::Laplacian(gray, lap, CV_32F, 3);
      lap = cv::abs(lap);
      cv::GaussianBlur(lap, lap, cv::Size(0, 0), 2.0);
      maps[i] = (lap + 1.0f) * static_cast<float>(w[i]);
      sum = sum.empty() ? maps[i].clone() : sum + maps[i];
    }
    for (auto& m : maps) m /= sum;
  } else {
    for (size_t i = 0; i < images.size(); ++i)
      maps[i] = cv::Mat(images[0].size(), CV_32F, cv::Scalar(static_cast<float>(w[i])));
  }
  cv::Mat acc(images[0].size(), CV_32FC3, cv::Scalar::all(0));
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat f, m3;
    images[i].convertTo(f, CV_32FC3);
    cv::Mat chans[] = {maps[i], maps[i], maps[i]};
    cv::merge(chans, 3, m3);
    acc += f.mul(m3);
  }
  cv::Mat out;
  acc.convertTo(out, CV_8UC3);  // saturating, rounded
  return out;
}

EnhancementChain::EnhancementChain(const Mission& mission, const PluginRegistry& registry, Options options)
    : options_(options), registry_(registry) {
  frame_.run_id = options_.run_id != 0 ? options_.run_id : next_run_id();
  const auto& c = mission.config;
  for (const auto& e : c.enhancers()) base_params_[e.plugin()] = aie::sdk::to_param_set(e.params());
  if (c.has_classifier())
    classifier_ = std::make_unique<Classifier>(registry.get(c.classifier().plugin(), AIE_KIND_CLASSIFIER, "classifier"),
                                               aie::sdk::to_param_set(c.classifier().params()));
  if (c.has_fusion())
    fusion_ = std::make_unique<Fusion>(registry.get(c.fusion().plugin(), AIE_KIND_FUSION, "fusion"),
                                     aie::sdk::to_param_set(c.fusion().params()));
  fixed_plan_ = c.fixed_plan();
  // Create one instance of each enhancer now, so a bad parameter fails before the first frame.
  for (const auto& e : c.enhancers()) enhancer(e.plugin(), 0);
}

EnhancementChain::~EnhancementChain() = default;

int EnhancementChain::slot_of(const std::string& plugin, int branch) const {
  if (base_params_.count(plugin) == 0) return branch;  // enhancer() refuses it, naming the mission
  const auto lib = registry_.get(plugin, AIE_KIND_ENHANCER, "enhancer");
  // One instance for a stateful plugin: per-branch instances would each see
  // only the frames whose plan used their branch. A parallel-safe one needs
  // no more than one either.
  if (!lib->stateless() || (lib->flags() & AIE_FLAG_PARALLEL_SAFE)) return 0;
  return branch;
}

Enhancer& EnhancementChain::enhancer(const std::string& plugin, int slot) {
  auto key = std::make_pair(plugin, slot);
  auto it = enhancers_.find(key);
  if (it != enhancers_.end()) return *it->second;
  auto base = base_params_.find(plugin);
  if (base == base_params_.end())
    throw PluginError("the plan names enhancer '" + plugin + "', which the mission does not list");
  auto inst = std::make_unique<Enhancer>(registry_.get(plugin, AIE_KIND_ENHANCER, "enhancer"), base->second);
  return *enhancers_.emplace(key, std::move(inst)).first->second;
}

void EnhancementChain::run_step(const aie::v1::Step& step, int slot, const cv::Mat& in, cv::Mat& out,
                                StepReport& report) {
  const auto t0 = std::chrono::steady_clock::now();
  report.plugin = step.plugin();
  report.overrides = aie::sdk::to_param_set(step.params());
  report.metrics = enhancer(step.plugin(), slot).enhance(in, out, report.overrides, &frame_);
  report.ms = ms_since(t0);
}

cv::Mat EnhancementChain::run_plan(const aie::v1::EnhancementPlan& plan, const cv::Mat& in,
                                   FrameEnhancement& result) {
  cv::Mat cur = in;
  for (const auto& stage : plan.stages()) {
    if (stage.has_step()) {
      cv::Mat out;
      StepReport rep;
      run_step(stage.step(), 0, cur, out, rep);
      result.steps.push_back(rep);
      cur = out;
    } else if (stage.has_parallel()) {
      const auto& group = stage.parallel();
      const int nb = group.branches_size();
      // Instances must exist before threads start (the map is not thread-safe).
      // An instance that two branches share, unless it is parallel-safe,
      // makes the group run its branches in order on this thread.
      std::vector<std::vector<int>> slots(nb);
      std::map<std::pair<std::string, int>, int> used_by;  // instance -> first branch using it
      bool shared = false;
      for (int b = 0; b < nb; ++b) {
        for (const auto& st : group.branches(b).steps()) {
          const int slot = slot_of(st.plugin(), b);
          slots[b].push_back(slot);
          enhancer(st.plugin(), slot);
          const auto key = std::make_pair(st.plugin(), slot);
          const auto first = used_by.emplace(key, b).first->second;
          const bool concurrent_ok = (registry_.get(st.plugin())->flags() & AIE_FLAG_PARALLEL_SAFE) != 0;
          shared = shared || (first != b && !concurrent_ok);
        }
      }
      std::vector<cv::Mat> outs(nb);
      std::vector<std::vector<StepReport>> reports(nb);
      auto run_branch = [&](int b) {
        cv::Mat x = cur;
        for (int i = 0; i < group.branches(b).steps_size(); ++i) {
          cv::Mat y;
          StepReport rep;
          run_step(group.branches(b).steps(i), slots[b][i], x, y, rep);
          reports[b].push_back(rep);
          x = y;
        }
        outs[b] = x;
      };
      std::vector<std::future<void>> futures;
      const auto policy = shared ? std::launch::deferred : std::launch::async;
      for (int b = 1; b < nb; ++b) futures.push_back(std::async(policy, run_branch, b));
      std::exception_ptr first_error;
      try {
        run_branch(0);
      } catch (...) {
        first_error = std::current_exception();
      }
      for (auto& f : futures) {
        try {
          f.get();
        } catch (...) {
          if (!first_error) first_error = std::current_exception();
        }
      }
      if (first_error) std::rethrow_exception(first_error);
      std::vector<double> weights;
      for (int b = 0; b < nb; ++b) {
        weights.push_back(group.branches(b).weight());
        for (auto& r : reports[b]) result.steps.push_back(r);
      }
      cur = fuse_branches(outs, weights, group.method());
    }
  }
  return cur;
}

FrameEnhancement EnhancementChain::process(const cv::Mat& frame, uint64_t index, double timestamp) {
  const auto t_start = std::chrono::steady_clock::now();
  FrameEnhancement r;
  const cv::Mat bgr = frame_as_bgr(frame, index);
  r.image = bgr;
  if (any_frame_ && index <= frame_.index) frame_.run_id = next_run_id();
  any_frame_ = true;
  frame_.index = index;
  frame_.timestamp = timestamp;
  try {
    if (classifier_) {
      auto t0 = std::chrono::steady_clock::now();
      r.classification = classifier_->classify(bgr, &frame_);
      r.label = r.classification.label();
      r.classify_ms = ms_since(t0);

      t0 = std::chrono::steady_clock::now();
      auto& a = r.assessment;
      a.set_frame_index(index);
      a.set_timestamp(timestamp);
      a.set_width(bgr.cols);
      a.set_height(bgr.rows);
      a.set_label(r.label);
      *a.mutable_probabilities() = r.classification.probabilities();
      a.mutable_metrics()->set_brightness(aie::metrics::average_brightness(bgr));
      a.mutable_metrics()->set_uism(aie::metrics::uism(bgr));
      a.mutable_metrics()->set_contrast(aie::metrics::rms_contrast(bgr));
      a.mutable_metrics()->set_noise(aie::metrics::noise_sigma(bgr));
      if (bgr.rows >= aie::metrics::kBlockContrastSide && bgr.cols >= aie::metrics::kBlockContrastSide)
        a.mutable_metrics()->set_block_contrast(aie::metrics::block_contrast(bgr));
      r.assess_ms = ms_since(t0);

      t0 = std::chrono::steady_clock::now();
      r.plan = fusion_->plan(a, &frame_);
      r.plan_ms = ms_since(t0);
    } else {
      r.plan = fixed_plan_;
    }
    r.chain = describe_plan(r.plan);
    const auto t0 = std::chrono::steady_clock::now();
    r.image = run_plan(r.plan, bgr, r);
    r.enhance_ms = ms_since(t0);
  } catch (const std::exception& e) {
    if (options_.strict) throw PluginError("frame " + std::to_string(index) + ": " + e.what());
    r.failed = true;
    r.error = e.what();
    r.image = bgr;
    if (r.chain.empty()) r.chain = "none";
  }
  r.total_ms = ms_since(t_start);
  return r;
}

}  // namespace aie::host
