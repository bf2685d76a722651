// The clahe_sub enhancer plugin: SUB-CLAHE behind the AIE C ABI.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/sdk/opencv.hpp"
#include "aie/sdk/plugin.hpp"
#include "sub_clahe.hpp"

namespace {

using aie::sdk::integer_param;
using aie::sdk::number_param;

class SubClaheEnhancer : public aie::sdk::Enhancer {
 public:
  // Each frame on its own; scratch buffers only: instances may run per branch.
  static constexpr uint32_t flags() { return AIE_FLAG_STATELESS; }
  static std::vector<aie::v1::ParamSpec> param_specs() {
    const char* beta_doc =
        "%s channel's beta in N_c = N_a + beta (u_x u_y - N_a): 0 flat tile histogram, 1 no "
        "clipping; OpenCV clipLimit c = 1 + 255 beta";
    auto doc = [&](const char* ch) {
      char buf[400];
      std::snprintf(buf, sizeof buf, beta_doc, ch);
      return std::string(buf);
    };
    return {
        number_param("beta_b", 0.01, 0.0, 1.0, doc("Blue")),
        number_param("beta_g", 0.01, 0.0, 1.0, doc("Green")),
        number_param("beta_r", 0.01, 0.0, 1.0, doc("Red")),
        integer_param("grid_cols", 8, 8, 16, "tiles across the image (the paper uses 8 to 16)", "tiles"),
        integer_param("grid_rows", 8, 8, 16, "tiles down the image (the paper uses 8 to 16)", "tiles"),
        aie::sdk::flag_param("iterate", true,
                             "redistribute the clipped excess until no bin exceeds N_c (the paper's step 5); "
                             "false spreads it once, as OpenCV's CLAHE does"),
        number_param("denoise_sigma", 0.0, 0.0, 3.0,
                     "Gaussian smoothing of the input before equalisation (0: off); equalising a dark "
                     "frame amplifies its sensor noise, which feature detectors then lock onto",
                     "px"),
    };
  }

  explicit SubClaheEnhancer(const aie::sdk::Params&) {}

  void enhance(const aie_image& in, aie_image& out, const aie::sdk::Params& p,
               aie::v1::EnhancerMetrics& metrics) override {
    aie::sdk::check_image(&in, {AIE_PIXEL_BGR8});
    aie::clahe_sub::SubClaheSettings s;
    s.beta = {p.number("beta_b"), p.number("beta_g"), p.number("beta_r")};
    s.grid_cols = static_cast<int>(p.integer("grid_cols"));
    s.grid_rows = static_cast<int>(p.integer("grid_rows"));
    s.iterate = p.flag("iterate");
    cv::Mat src = aie::sdk::as_mat(in);
    const double sigma = p.number("denoise_sigma");
    if (sigma > 0) {
      cv::Mat smooth;
      cv::GaussianBlur(src, smooth, cv::Size(0, 0), sigma);
      src = smooth;
    }
    if (src.cols / s.grid_cols < 2 || src.rows / s.grid_rows < 2)
      throw aie::sdk::ImageError("clahe_sub: image " + std::to_string(src.cols) + "x" +
                                 std::to_string(src.rows) + " is too small for a " +
                                 std::to_string(s.grid_cols) + "x" + std::to_string(s.grid_rows) +
                                 " grid (tiles need at least 2x2 pixels)");
    cv::Mat dst = aie::sdk::as_mat(out);
    aie::clahe_sub::SubClaheReport report;
    if (dst.data == src.data) {  // in-place call: work on a copy
      cv::Mat tmp;
      aie::clahe_sub::sub_clahe(src.clone(), tmp, s, &report);
      tmp.copyTo(dst);
    } else {
      aie::clahe_sub::sub_clahe(src, dst, s, &report);
    }
    const char* names[3] = {"b", "g", "r"};
    for (int c = 0; c < 3; ++c) {
      aie::sdk::add_metric(metrics, std::string("clip_threshold_") + names[c], report.clip_threshold[c]);
      aie::sdk::add_metric(metrics, std::string("clipped_fraction_") + names[c], report.clipped_fraction[c]);
    }
  }
};

}  // namespace

AIE_ENHANCER_PLUGIN(SubClaheEnhancer, "clahe_sub", "1.0.0",
                    "SUB-CLAHE: per-channel (B, G, R) contrast-limited adaptive histogram equalisation for low light")
