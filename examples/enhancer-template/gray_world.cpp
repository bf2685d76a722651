// Gray-world white balance: scales B, G and R so their means become equal,
// which removes the blue-green cast of underwater frames. A complete AIE
// enhancer plugin: parameters with ranges, metrics, errors, the ABI entry.
#include <algorithm>

#include <opencv2/core.hpp>

#include "aie/sdk/opencv.hpp"
#include "aie/sdk/plugin.hpp"

namespace {

class GrayWorld : public aie::sdk::Enhancer {
 public:
  // Each frame on its own: the host may run several frames or branches at once.
  static constexpr uint32_t flags() { return AIE_FLAG_STATELESS; }
  static std::vector<aie::v1::ParamSpec> param_specs() {
    return {aie::sdk::number_param("strength", 1.0, 0.0, 1.0, "0 leaves the frame, 1 fully equalises the channel means"),
            aie::sdk::number_param("max_gain", 3.0, 1.0, 10.0, "largest gain applied to one channel")};
  }

  explicit GrayWorld(const aie::sdk::Params&) {}

  void enhance(const aie_image& in, aie_image& out, const aie::sdk::Params& p,
               aie::v1::EnhancerMetrics& metrics) override {
    aie::sdk::check_image(&in, {AIE_PIXEL_BGR8});
    const cv::Mat src = aie::sdk::as_mat(in);
    cv::Mat dst = aie::sdk::as_mat(out);  // host memory: write into it, never reallocate
    const cv::Scalar mean = cv::mean(src);
    const double gray = (mean[0] + mean[1] + mean[2]) / 3.0;
    const double strength = p.number("strength"), max_gain = p.number("max_gain");
    std::vector<cv::Mat> ch;
    cv::split(src, ch);
    const char* names[] = {"gain_b", "gain_g", "gain_r"};
    for (int c = 0; c < 3; ++c) {
      // A black channel has no colour to balance: keep it.
      const double full = mean[c] > 1e-3 ? std::min(gray / mean[c], max_gain) : 1.0;
      const double gain = 1.0 + strength * (full - 1.0);
      ch[c].convertTo(ch[c], CV_8U, gain);
      aie::sdk::add_metric(metrics, names[c], gain);
    }
    cv::merge(ch, dst);
  }
};

}  // namespace

AIE_ENHANCER_PLUGIN(GrayWorld, "gray_world", "1.0.0", "gray-world white balance (example out-of-tree plugin)")
