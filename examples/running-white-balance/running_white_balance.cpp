// Running white balance: the gray-world gains of enhancer-template, computed
// from the channel means averaged over the last `time_constant` seconds of
// the run instead of over one frame, so that a frame dominated by one
// coloured object does not swing the colour of the whole sequence. A
// temporal enhancer: it uses the frame context (timestamp, run id), keeps
// state between frames (so it declares STATEFUL_IN_ORDER) and logs through
// the host's services.
#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

#include "aie/sdk/opencv.hpp"
#include "aie/sdk/plugin.hpp"

namespace {

class RunningWhiteBalance : public aie::sdk::Enhancer {
 public:
  // State between frames: the host gives one instance all frames, in order.
  static constexpr uint32_t flags() { return AIE_FLAG_STATEFUL_IN_ORDER; }

  static std::vector<aie::v1::ParamSpec> param_specs() {
    return {aie::sdk::number_param("time_constant", 1.0, 0.0, 60.0,
                                   "how long the channel means are averaged over (0: this frame only)", "s"),
            aie::sdk::number_param("strength", 1.0, 0.0, 1.0, "0 leaves the frame, 1 fully equalises the channel means"),
            aie::sdk::number_param("max_gain", 3.0, 1.0, 10.0, "largest gain applied to one channel")};
  }

  RunningWhiteBalance(const aie::sdk::Params& p, const aie::sdk::Host& host)
      : tau_(p.number("time_constant")), host_(host) {}

  void enhance_frame(const aie::sdk::Frame& frame, const aie_image& in, aie_image& out, const aie::sdk::Params& p,
                     aie::v1::EnhancerMetrics& metrics) override {
    aie::sdk::check_image(&in, {AIE_PIXEL_BGR8});
    const cv::Mat src = aie::sdk::as_mat(in);
    cv::Mat dst = aie::sdk::as_mat(out);  // host memory: write into it, never reallocate
    const cv::Scalar mean = cv::mean(src);

    // Without a frame context (a host of ABI 1.0) there is no time to
    // average over: every frame is balanced on its own.
    const bool restart = !frame.known || frames_ == 0 || frame.run_id != run_ || !(frame.timestamp > last_t_);
    if (restart && frames_ > 0 && frame.known)
      host_.log(AIE_LOG_DEBUG, "run " + std::to_string(frame.run_id) + " from frame " + std::to_string(frame.index) +
                                   ": averaging starts afresh");
    const double keep = restart || tau_ <= 0 ? 0.0 : std::exp(-(frame.timestamp - last_t_) / tau_);
    for (int c = 0; c < 3; ++c) running_[c] = keep * running_[c] + (1.0 - keep) * mean[c];
    frames_ = restart ? 1 : frames_ + 1;
    run_ = frame.run_id;
    last_t_ = frame.timestamp;

    const double gray = (running_[0] + running_[1] + running_[2]) / 3.0;
    const double strength = p.number("strength"), max_gain = p.number("max_gain");
    std::vector<cv::Mat> ch;
    cv::split(src, ch);
    const char* names[] = {"gain_b", "gain_g", "gain_r"};
    for (int c = 0; c < 3; ++c) {
      // A black channel has no colour to balance: keep it.
      const double full = running_[c] > 1e-3 ? std::min(gray / running_[c], max_gain) : 1.0;
      const double gain = 1.0 + strength * (full - 1.0);
      ch[c].convertTo(ch[c], CV_8U, gain);
      aie::sdk::add_metric(metrics, names[c], gain);
    }
    cv::merge(ch, dst);
    aie::sdk::add_metric(metrics, "frames_averaged", static_cast<double>(frames_));
  }

 private:
  double tau_;
  aie::sdk::Host host_;
  double running_[3] = {0, 0, 0};
  uint64_t frames_ = 0;  // frames of this run averaged so far
  uint64_t run_ = 0;
  double last_t_ = 0;
};

}  // namespace

AIE_ENHANCER_PLUGIN(RunningWhiteBalance, "running_white_balance", "1.0.0",
                    "gray-world white balance over the last seconds of the run (example temporal plugin)")
