#include "aie/host/plugin_instance.hpp"

#include "aie/sdk/opencv.hpp"

namespace aie::host {

const char* status_name(aie_status st) {
  switch (st) {
    case AIE_OK: return "ok";
    case AIE_ERR_INVALID_ARGUMENT: return "invalid argument";
    case AIE_ERR_UNSUPPORTED_IMAGE: return "unsupported image";
    case AIE_ERR_OUT_OF_RANGE: return "out of range";
    case AIE_ERR_NOT_SUPPORTED: return "not supported";
    case AIE_ERR_INTERNAL: return "internal error";
  }
  return "unknown status";
}

PluginInstance::PluginInstance(PluginLibraryPtr lib, aie_plugin_kind expected, const aie::v1::ParamSet& params)
    : lib_(std::move(lib)) {
  if (!lib_) throw PluginError("no plugin library given");
  if (lib_->kind() != expected)
    throw PluginError("plugin '" + lib_->name() + "' (" + lib_->path() + ") is " + a_kind(lib_->kind()) +
                      ", not " + a_kind(expected));
  const std::string bytes = params.SerializeAsString();
  char err[1024] = {0};
  const aie_status st = lib_->table().create(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), &inst_,
                                             err, sizeof err);
  if (st != AIE_OK || inst_ == nullptr) {
    inst_ = nullptr;
    throw PluginError("plugin '" + lib_->name() + "': cannot create instance (" + status_name(st) +
                      "): " + (err[0] ? err : "no message"));
  }
}

PluginInstance::~PluginInstance() {
  if (inst_) lib_->table().destroy(inst_);
}

PluginInstance::PluginInstance(PluginInstance&& o) noexcept : lib_(std::move(o.lib_)), inst_(o.inst_) {
  o.inst_ = nullptr;
}

PluginInstance& PluginInstance::operator=(PluginInstance&& o) noexcept {
  if (this != &o) {
    if (inst_) lib_->table().destroy(inst_);
    lib_ = std::move(o.lib_);
    inst_ = o.inst_;
    o.inst_ = nullptr;
  }
  return *this;
}

void PluginInstance::check(aie_status st, const char* what) const {
  if (st == AIE_OK) return;
  const char* msg = lib_->table().last_error(inst_);
  throw PluginError("plugin '" + lib_->name() + "': " + what + " failed (" + status_name(st) +
                    "): " + (msg && msg[0] ? msg : "no message"));
}

aie::v1::ClassifierResult Classifier::classify(const cv::Mat& bgr) {
  const aie_image view = aie::sdk::as_view(bgr);
  aie_blob blob{nullptr, 0};
  check(lib_->table().classify(inst_, &view, &blob), "classify");
  aie::v1::ClassifierResult r;
  if (!r.ParseFromArray(blob.data, static_cast<int>(blob.size)))
    throw PluginError("plugin '" + name() + "': classify returned an unreadable ClassifierResult");
  return r;
}

aie::v1::EnhancerMetrics Enhancer::enhance(const cv::Mat& in, cv::Mat& out, const aie::v1::ParamSet& overrides) {
  if (in.empty()) throw PluginError("plugin '" + name() + "': enhance given an empty image");
  // A fresh buffer when out aliases in: plugins may read input after writing output.
  if (out.data == in.data) out = cv::Mat(in.size(), in.type());
  else out.create(in.size(), in.type());
  const aie_image in_view = aie::sdk::as_view(in);
  aie_image out_view = aie::sdk::as_view(out);
  const std::string ov = overrides.params_size() ? overrides.SerializeAsString() : std::string();
  aie_blob blob{nullptr, 0};
  check(lib_->table().enhance(inst_, &in_view, &out_view, reinterpret_cast<const uint8_t*>(ov.data()), ov.size(),
                              &blob),
        "enhance");
  aie::v1::EnhancerMetrics m;
  if (blob.size > 0 && !m.ParseFromArray(blob.data, static_cast<int>(blob.size)))
    throw PluginError("plugin '" + name() + "': enhance returned unreadable EnhancerMetrics");
  return m;
}

aie::v1::EnhancementPlan Fusion::plan(const aie::v1::FrameAssessment& assessment) {
  const std::string bytes = assessment.SerializeAsString();
  aie_blob blob{nullptr, 0};
  check(lib_->table().plan(inst_, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), &blob), "plan");
  aie::v1::EnhancementPlan p;
  if (!p.ParseFromArray(blob.data, static_cast<int>(blob.size)))
    throw PluginError("plugin '" + name() + "': plan returned an unreadable EnhancementPlan");
  return p;
}

}  // namespace aie::host
