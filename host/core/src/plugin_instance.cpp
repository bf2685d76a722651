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
    default: return "unknown status";
  }
}

namespace {

aie_frame_context context_of(const FrameContext& f) {
  aie_frame_context c{};
  c.struct_size = sizeof c;
  c.frame_index = f.index;
  c.timestamp = f.timestamp;
  c.run_id = f.run_id;
  return c;
}

// What a plugin changed in the output view the host gave it, "" if nothing.
std::string view_change(const aie_image& given, const aie_image& after) {
  if (after.data != given.data) return "pointed its output at other memory than the host's buffer";
  if (after.width != given.width || after.height != given.height)
    return "resized its output to " + std::to_string(after.width) + "x" + std::to_string(after.height) + " (the frame is " +
           std::to_string(given.width) + "x" + std::to_string(given.height) + ")";
  if (after.stride != given.stride || after.channels != given.channels || after.format != given.format)
    return "changed the stride, channels or format of its output";
  return "";
}

// Where a call failed: the plugin and its file.
std::string in_file(const PluginLibrary& lib) { return " (file " + lib.path() + ")"; }

// Runs one call into the plugin. An exception it lets out (the ABI forbids
// it; the SDK catches them) fails the call instead of unwinding the host.
template <class Call>
aie_status contained(const PluginLibrary& lib, const char* what, Call&& call) {
  try {
    return call();
  } catch (const std::exception& e) {
    throw PluginError("plugin '" + lib.name() + "': " + what + " let an exception out through the C ABI: " + e.what() +
                      in_file(lib));
  } catch (...) {
    throw PluginError("plugin '" + lib.name() + "': " + what + " let an exception out through the C ABI" + in_file(lib));
  }
}

}  // namespace

PluginInstance::PluginInstance(PluginLibraryPtr lib, aie_plugin_kind expected, const aie::v1::ParamSet& params)
    : lib_(std::move(lib)) {
  if (!lib_) throw PluginError("no plugin library given");
  if (lib_->kind() != expected)
    throw PluginError("plugin '" + lib_->name() + "' (" + lib_->path() + ") is " + a_kind(lib_->kind()) +
                      ", not " + a_kind(expected));
  const std::string bytes = params.SerializeAsString();
  char err[1024] = {0};
  const aie_plugin& t = lib_->table();
  const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
  const aie_status st = contained(*lib_, "create", [&] {
    return t.create_with_host ? t.create_with_host(data, bytes.size(), &lib_->host_services(), &inst_, err, sizeof err)
                              : t.create(data, bytes.size(), &inst_, err, sizeof err);
  });
  if (st != AIE_OK || inst_ == nullptr) {
    inst_ = nullptr;
    throw PluginError("plugin '" + lib_->name() + "': cannot create instance (" + status_name(st) +
                      "): " + (err[0] ? err : "no message") + in_file(*lib_));
  }
}

PluginInstance::~PluginInstance() {
  if (!inst_) return;
  // A destructor cannot report; an exception let out of destroy is dropped.
  try {
    lib_->table().destroy(inst_);
  } catch (...) {
  }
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
                    "): " + (msg && msg[0] ? msg : "no message") + in_file(*lib_));
}

aie::v1::ClassifierResult Classifier::classify(const cv::Mat& bgr, const FrameContext* frame) {
  const aie_image view = aie::sdk::as_view(bgr);
  aie_blob blob{nullptr, 0};
  const aie_plugin& t = lib_->table();
  if (frame && t.classify_frame) {
    const aie_frame_context c = context_of(*frame);
    check(contained(*lib_, "classify", [&] { return t.classify_frame(inst_, &c, &view, &blob); }), "classify");
  } else {
    check(contained(*lib_, "classify", [&] { return t.classify(inst_, &view, &blob); }), "classify");
  }
  aie::v1::ClassifierResult r;
  if (!r.ParseFromArray(blob.data, static_cast<int>(blob.size)))
    throw PluginError("plugin '" + name() + "': classify returned an unreadable ClassifierResult" + in_file(*lib_));
  return r;
}

aie::v1::EnhancerMetrics Enhancer::enhance(const cv::Mat& in, cv::Mat& out, const aie::v1::ParamSet& overrides,
                                           const FrameContext* frame) {
  if (in.empty()) throw PluginError("plugin '" + name() + "': enhance given an empty image");
  // A fresh buffer when out aliases in: plugins may read input after writing output.
  if (out.data == in.data) out = cv::Mat(in.size(), in.type());
  else out.create(in.size(), in.type());
  const aie_image in_view = aie::sdk::as_view(in);
  aie_image out_view = aie::sdk::as_view(out);
  const std::string ov = overrides.params_size() ? overrides.SerializeAsString() : std::string();
  const aie_image given = out_view;
  const auto* ov_data = reinterpret_cast<const uint8_t*>(ov.data());
  aie_blob blob{nullptr, 0};
  const aie_plugin& t = lib_->table();
  if (frame && t.enhance_frame) {
    const aie_frame_context c = context_of(*frame);
    check(contained(*lib_, "enhance",
                    [&] { return t.enhance_frame(inst_, &c, &in_view, &out_view, ov_data, ov.size(), &blob); }),
          "enhance");
  } else {
    check(contained(*lib_, "enhance", [&] { return t.enhance(inst_, &in_view, &out_view, ov_data, ov.size(), &blob); }),
          "enhance");
  }
  // The pixels must be where the host looks for them: a view pointed
  // elsewhere or resized would hand SLAM a frame the plugin never wrote.
  const std::string changed = view_change(given, out_view);
  if (!changed.empty()) throw PluginError("plugin '" + name() + "': enhance " + changed + in_file(*lib_));
  aie::v1::EnhancerMetrics m;
  if (blob.size > 0 && !m.ParseFromArray(blob.data, static_cast<int>(blob.size)))
    throw PluginError("plugin '" + name() + "': enhance returned unreadable EnhancerMetrics" + in_file(*lib_));
  return m;
}

aie::v1::EnhancementPlan Fusion::plan(const aie::v1::FrameAssessment& assessment, const FrameContext* frame) {
  const std::string bytes = assessment.SerializeAsString();
  const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
  aie_blob blob{nullptr, 0};
  const aie_plugin& t = lib_->table();
  if (frame && t.plan_frame) {
    const aie_frame_context c = context_of(*frame);
    check(contained(*lib_, "plan", [&] { return t.plan_frame(inst_, &c, data, bytes.size(), &blob); }), "plan");
  } else {
    check(contained(*lib_, "plan", [&] { return t.plan(inst_, data, bytes.size(), &blob); }), "plan");
  }
  aie::v1::EnhancementPlan p;
  if (!p.ParseFromArray(blob.data, static_cast<int>(blob.size)))
    throw PluginError("plugin '" + name() + "': plan returned an unreadable EnhancementPlan" + in_file(*lib_));
  return p;
}

}  // namespace aie::host
