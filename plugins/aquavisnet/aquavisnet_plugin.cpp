// The `aquavisnet` classifier plugin: runs an AquaVisNet ONNX model with
// OpenCV's DNN module (no libtorch at run time) and returns the label and
// the four class probabilities, optionally every Nth frame and smoothed.
#include <dlfcn.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/dnn.hpp>

#include "aie/aquavisnet/load_model.hpp"
#include "aie/aquavisnet/model.hpp"
#include "aie/aquavisnet/smoothing.hpp"
#include "aie/sdk/opencv.hpp"
#include "aie/sdk/plugin.hpp"

namespace fs = std::filesystem;
using aie::sdk::ParamError;

namespace {

constexpr const char* kShippedModel = "aquavisnet.onnx";

// The folder this plugin file was loaded from.
fs::path plugin_dir() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&plugin_dir), &info) == 0 || info.dli_fname == nullptr) return {};
  return fs::path(info.dli_fname).parent_path();
}

// Search order (README): an absolute path as given; a relative path against
// the current directory, then against <plugin dir>/models/. Empty = the
// shipped model, <plugin dir>/models/aquavisnet.onnx.
fs::path resolve_model(const std::string& given) {
  const fs::path models = plugin_dir() / "models";
  std::vector<fs::path> tried;
  if (given.empty()) {
    tried.push_back(models / kShippedModel);
  } else if (fs::path(given).is_absolute()) {
    tried.push_back(given);
  } else {
    tried.push_back(fs::current_path() / given);
    tried.push_back(models / given);
  }
  for (const auto& p : tried) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p;
  }
  std::string list;
  for (const auto& p : tried) list += (list.empty() ? "" : ", ") + p.string();
  throw ParamError(ParamError::Kind::Range, "aquavisnet: model file not found (tried " + list + ")");
}

// Loads the model and proves it is an AquaVisNet (load_model.hpp); a
// refusal is a parameter out of range, its message naming the file.
cv::dnn::Net load_checked(const fs::path& path) {
  try {
    return aie::aquavisnet::load_checked_model(path);
  } catch (const aie::aquavisnet::ModelError& e) {
    throw ParamError(ParamError::Kind::Range, e.what());
  }
}

class AquaVisNet : public aie::sdk::Classifier {
 public:
  // It counts frames (every_n) and smooths its label over them.
  static constexpr uint32_t flags() { return AIE_FLAG_STATEFUL_IN_ORDER; }
  static std::vector<aie::v1::ParamSpec> param_specs() {
    return {
        aie::sdk::text_param("model", "", {},
                             "ONNX model; empty = the shipped model next to the plugin (models/aquavisnet.onnx); "
                             "a relative path is tried against the current directory, then <plugin dir>/models/"),
        aie::sdk::integer_param("every_n", 3, 1, 1000,
                                "run the network on every Nth frame and hold the label in between", "frames"),
        aie::sdk::integer_param("window", 3, 1, 100,
                                "temporal smoothing: average the probabilities of the last N network runs", "runs"),
        aie::sdk::number_param("hysteresis", 0.1, 0.0, 1.0,
                               "switch the held label only when another class leads it by this much in the average"),
    };
  }

  explicit AquaVisNet(const aie::sdk::Params& p)
      : model_path_(resolve_model(p.text("model"))),
        net_(load_checked(model_path_)),
        every_n_(p.integer("every_n")),
        smoother_(static_cast<int>(p.integer("window")), p.number("hysteresis")) {}

  void classify(const aie_image& in, aie::v1::ClassifierResult& result) override {
    const bool run = smoother_.empty() || frame_ % every_n_ == 0;
    ++frame_;
    if (run) {
      aie::aquavisnet::preprocess(aie::sdk::as_mat(in), blob_);
      net_.setInput(blob_);
      const cv::Mat out = net_.forward();
      aie::aquavisnet::Probabilities p{};
      for (int c = 0; c < aie::aquavisnet::kNumClasses; ++c) {
        const float v = out.ptr<float>()[c];
        if (!std::isfinite(v)) throw std::runtime_error("aquavisnet: the model produced a non-finite probability");
        p[c] = v;
      }
      smoother_.add(p);
    }
    result.set_label(aie::aquavisnet::labels()[smoother_.label()]);
    result.set_fresh(run);
    for (int c = 0; c < aie::aquavisnet::kNumClasses; ++c) {
      auto* cp = result.add_probabilities();
      cp->set_label(aie::aquavisnet::labels()[c]);
      cp->set_probability(smoother_.probabilities()[c]);
    }
  }

 private:
  fs::path model_path_;
  cv::dnn::Net net_;
  int64_t every_n_;
  aie::aquavisnet::LabelSmoother smoother_;
  int64_t frame_ = 0;
  cv::Mat blob_;
};

}  // namespace

AIE_CLASSIFIER_PLUGIN(AquaVisNet, "aquavisnet", "1.0.0",
                      "AquaVisNet environment classifier (normal, lowlight, turbid, lowlight_turbid), ONNX via OpenCV DNN")
