// The dcp_uti enhancer plugin: DCP-UTI behind the AIE C ABI.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/sdk/opencv.hpp"
#include "aie/sdk/plugin.hpp"
#include "dcp_uti.hpp"

namespace {

using aie::sdk::flag_param;
using aie::sdk::integer_param;
using aie::sdk::number_param;

// Smallest frame accepted: the dark channel and the guided filter need some area.
constexpr int kMinSide = 8;

class DcpUtiEnhancer : public aie::sdk::Enhancer {
 public:
  // Each frame on its own (the processor keeps buffers, not results): instances may run per branch.
  static constexpr uint32_t flags() { return AIE_FLAG_STATELESS; }
  static std::vector<aie::v1::ParamSpec> param_specs() {
    return {
        integer_param("patch_size", 15, 3, 51, "side of the dark-channel patch Omega", "px"),
        number_param("omega", 0.95, 0.5, 1.0,
                     "turbidity limiting parameter of t = 1 - omega min(min(U/B)); lower keeps more haze"),
        number_param("t0", 0.1, 0.05, 0.5, "floor of the transmission in E = (U - B) / max(t, t0) + B"),
        number_param("clarity", 0.5, 0.0, 3.0,
                     "detail gain after restoration: E + clarity (E - GaussianBlur(E, clarity_sigma))"),
        number_param("clarity_sigma", 1.5, 0.5, 5.0, "Gaussian sigma of the clarity detail layer", "px"),
        integer_param("refine_radius", 30, 2, 120, "guided-filter radius of the transmission refinement", "px"),
        number_param("refine_eps", 1e-3, 1e-5, 0.1, "guided-filter regulariser (gray guide in [0, 1])"),
        integer_param("refine_subsample", 4, 1, 8,
                      "the guided filter's coefficients are computed on an image this many times smaller"),
        flag_param("refine", true, "refine the raw transmission with the guided filter"),
        number_param("bright_fraction", 0.001, 0.0001, 0.01,
                     "share of the brightest dark-channel pixels that are background-light candidates"),
        flag_param("chromatic_check", true,
                   "refuse background-light candidates whose colour differs from the water's "
                   "(a white object or a lamp)"),
        number_param("chroma_tolerance", 0.08, 0.01, 0.5,
                     "largest L1 distance of a candidate's chromaticity from the water colour"),
        number_param("denoise_sigma", 0.0, 0.0, 3.0,
                     "Gaussian pre-smoothing before restoration (0 = off): dividing by a small t "
                     "amplifies sensor noise by 1/t",
                     "px"),
    };
  }

  explicit DcpUtiEnhancer(const aie::sdk::Params&) {}

  void enhance(const aie_image& in, aie_image& out, const aie::sdk::Params& p,
               aie::v1::EnhancerMetrics& metrics) override {
    aie::sdk::check_image(&in, {AIE_PIXEL_BGR8});
    if (in.width < kMinSide || in.height < kMinSide)
      throw aie::sdk::ImageError("dcp_uti: image " + std::to_string(in.width) + "x" +
                                 std::to_string(in.height) + " is too small (needs at least " +
                                 std::to_string(kMinSide) + "x" + std::to_string(kMinSide) + ")");
    aie::dcp_uti::DcpSettings s;
    s.patch_size = static_cast<int>(p.integer("patch_size"));
    s.omega = p.number("omega");
    s.t0 = p.number("t0");
    s.clarity = p.number("clarity");
    s.clarity_sigma = p.number("clarity_sigma");
    s.refine_radius = static_cast<int>(p.integer("refine_radius"));
    s.refine_eps = p.number("refine_eps");
    s.refine_subsample = static_cast<int>(p.integer("refine_subsample"));
    s.refine = p.flag("refine");
    s.bright_fraction = p.number("bright_fraction");
    s.chromatic_check = p.flag("chromatic_check");
    s.chroma_tolerance = p.number("chroma_tolerance");
    cv::Mat src = aie::sdk::as_mat(in);
    const double sigma = p.number("denoise_sigma");
    if (sigma > 0) {
      cv::GaussianBlur(src, smooth_, cv::Size(0, 0), sigma);
      src = smooth_;
    }
    cv::Mat dst = aie::sdk::as_mat(out);
    aie::dcp_uti::DcpReport r;
    if (dst.data == src.data) {  // in-place call: work on a copy of the input
      processor_.run(src.clone(), dst, s, &r);
    } else {
      processor_.run(src, dst, s, &r);
    }
    aie::sdk::add_metric(metrics, "background_b", r.background[0]);
    aie::sdk::add_metric(metrics, "background_g", r.background[1]);
    aie::sdk::add_metric(metrics, "background_r", r.background[2]);
    aie::sdk::add_metric(metrics, "mean_transmission", r.mean_transmission);
    aie::sdk::add_metric(metrics, "background_candidates", r.candidates);
    aie::sdk::add_metric(metrics, "background_rejected", r.rejected);
    aie::sdk::add_metric(metrics, "background_fallback", r.background_fallback ? 1.0 : 0.0);
  }

 private:
  aie::dcp_uti::DcpUtiProcessor processor_;  // buffers reused from frame to frame
  cv::Mat smooth_;                            // the pre-smoothed input, when denoise_sigma > 0
};

}  // namespace

AIE_ENHANCER_PLUGIN(DcpUtiEnhancer, "dcp_uti", "1.0.0",
                    "DCP-UTI: dark-channel-prior restoration of turbid underwater images with a clarity gain")
