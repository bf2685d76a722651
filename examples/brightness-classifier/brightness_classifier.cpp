// A classifier plugin: labels a frame `lowlight` when its mean luma is under
// a threshold, else `normal`, with probabilities from a logistic of the
// distance to the threshold. The smallest complete classifier: parameters
// with ranges, a result with probabilities, stateless (so the host may run
// it on several frames at once).
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/sdk/opencv.hpp"
#include "aie/sdk/plugin.hpp"

namespace {

class BrightnessClassifier : public aie::sdk::Classifier {
 public:
  // Each frame on its own.
  static constexpr uint32_t flags() { return AIE_FLAG_STATELESS; }

  static std::vector<aie::v1::ParamSpec> param_specs() {
    return {aie::sdk::number_param("dark_below", 60.0, 1.0, 254.0, "mean luma (0-255) under which a frame is lowlight"),
            aie::sdk::number_param("softness", 8.0, 0.1, 100.0,
                                   "luma levels over which P(lowlight) goes from 73 % to 27 % around the threshold")};
  }

  explicit BrightnessClassifier(const aie::sdk::Params& p)
      : dark_below_(p.number("dark_below")), softness_(p.number("softness")) {}

  void classify(const aie_image& in, aie::v1::ClassifierResult& result) override {
    // The SDK has checked that the input is BGR8.
    cv::Mat gray;
    cv::cvtColor(aie::sdk::as_mat(in), gray, cv::COLOR_BGR2GRAY);
    const double luma = cv::mean(gray)[0];
    const double p_dark = 1.0 / (1.0 + std::exp((luma - dark_below_) / softness_));
    result.set_label(p_dark >= 0.5 ? "lowlight" : "normal");
    result.set_fresh(true);  // computed on this frame, not carried over
    auto* dark = result.add_probabilities();
    dark->set_label("lowlight");
    dark->set_probability(p_dark);
    auto* normal = result.add_probabilities();
    normal->set_label("normal");
    normal->set_probability(1.0 - p_dark);
  }

 private:
  double dark_below_, softness_;
};

}  // namespace

AIE_CLASSIFIER_PLUGIN(BrightnessClassifier, "brightness_classifier", "1.0.0",
                      "lowlight / normal by mean luma (example classifier plugin)")
