// C++ SDK for plugin authors: derive from Enhancer, Classifier or Fusion,
// declare your parameters, and one macro gives you the C entry point with
// parameter validation and the exception boundary handled.
//
//   struct GrayWorld : aie::sdk::Enhancer {
//     static std::vector<aie::v1::ParamSpec> param_specs();
//     static constexpr uint32_t flags() { return AIE_FLAG_STATELESS; }  // optional
//     explicit GrayWorld(const aie::sdk::Params& p);  // or (const Params&, const Host&)
//     void enhance(const aie_image& in, aie_image& out, const aie::sdk::Params& p,
//                  aie::v1::EnhancerMetrics& m) override;
//   };
//   AIE_ENHANCER_PLUGIN(GrayWorld, "gray_world", "1.0.0", "gray-world white balance")
//
// A plugin that needs the frame's index, timestamp or run overrides
// enhance_frame (classify_frame, plan_frame) instead; flags() declares how
// the host may run it (aie/plugin_api.h, "Threads"; none = stateful in order).
// A constructor taking a Host gets the host's log, clock and ABI version.
//
// Everything the class throws is caught here: ParamError becomes
// AIE_ERR_OUT_OF_RANGE / AIE_ERR_INVALID_ARGUMENT, ImageError becomes
// AIE_ERR_UNSUPPORTED_IMAGE, anything else AIE_ERR_INTERNAL; the message is
// kept for last_error().
#pragma once

#include <chrono>
#include <cstring>
#include <exception>
#include <initializer_list>
#include <memory>
#include <string>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "aie/plugin_api.h"
#include "aie/sdk/params.hpp"
#include "frame.pb.h"
#include "plan.pb.h"
#include "plugin.pb.h"

namespace aie::sdk {

// Thrown for an input image the plugin cannot take.
struct ImageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

inline const char* format_name(aie_pixel_format f) {
  switch (f) {
    case AIE_PIXEL_GRAY8: return "gray8";
    case AIE_PIXEL_BGR8: return "bgr8";
    case AIE_PIXEL_BGRA8: return "bgra8";
    case AIE_PIXEL_GRAY16: return "gray16";
  }
  return "unknown";
}

inline int format_channels(aie_pixel_format f) {
  switch (f) {
    case AIE_PIXEL_GRAY8: case AIE_PIXEL_GRAY16: return 1;
    case AIE_PIXEL_BGR8: return 3;
    case AIE_PIXEL_BGRA8: return 4;
  }
  return 0;
}

inline int format_bytes_per_channel(aie_pixel_format f) { return f == AIE_PIXEL_GRAY16 ? 2 : 1; }

// Checks that a view is well formed and of one of the accepted formats.
inline void check_image(const aie_image* img, std::initializer_list<aie_pixel_format> accepted,
                        const char* role = "input") {
  if (img == nullptr) throw ImageError(std::string(role) + " image is NULL");
  if (img->width <= 0 || img->height <= 0)
    throw ImageError(std::string(role) + " image is empty (" + std::to_string(img->width) + "x" +
                     std::to_string(img->height) + ")");
  if (img->data == nullptr) throw ImageError(std::string(role) + " image has no pixel data");
  if (format_channels(img->format) == 0 || img->channels != format_channels(img->format))
    throw ImageError(std::string(role) + " image: channels (" + std::to_string(img->channels) +
                     ") do not match its pixel format");
  const size_t row = static_cast<size_t>(img->width) * img->channels * format_bytes_per_channel(img->format);
  if (img->stride < row) throw ImageError(std::string(role) + " image: stride smaller than a row");
  bool ok = false;
  std::string list;
  for (auto f : accepted) {
    ok = ok || f == img->format;
    list += (list.empty() ? "" : ", ") + std::string(format_name(f));
  }
  if (!ok)
    throw ImageError(std::string(role) + " image is " + format_name(img->format) + ", this plugin takes " + list);
}

// The frame a call is about. known is false when the host passed none (a
// host of ABI 1.0, or a call made without one): then only the call order
// tells frames apart.
struct Frame {
  bool known = false;
  uint64_t index = 0;
  double timestamp = 0;  // seconds
  uint64_t run_id = 0;   // changes when a new run starts; never 0 when known

  static Frame from(const aie_frame_context* c) {
    Frame f;
    if (c == nullptr) return f;
    f.known = true;
    if (AIE_HAS_FIELD(c, aie_frame_context, frame_index)) f.index = c->frame_index;
    if (AIE_HAS_FIELD(c, aie_frame_context, timestamp)) f.timestamp = c->timestamp;
    if (AIE_HAS_FIELD(c, aie_frame_context, run_id)) f.run_id = c->run_id;
    return f;
  }
};

// The host's services (ABI 1.1), or stand-ins where the host offers none: a
// log that drops lines and the process's steady clock.
class Host {
 public:
  Host() = default;
  explicit Host(const aie_host_services* services) : s_(services) {}

  // The host's ABI version; 1.0 for a host that passed no services.
  uint32_t abi_major() const { return s_ && AIE_HAS_FIELD(s_, aie_host_services, abi_major) ? s_->abi_major : 1u; }
  uint32_t abi_minor() const { return s_ && AIE_HAS_FIELD(s_, aie_host_services, abi_minor) ? s_->abi_minor : 0u; }

  bool has_log() const { return s_ && AIE_HAS_FIELD(s_, aie_host_services, log) && s_->log; }
  // level: AIE_LOG_TRACE .. AIE_LOG_ERROR.
  void log(int32_t level, const std::string& message) const {
    if (has_log()) s_->log(s_->host_data, level, message.c_str());
  }

  uint64_t monotonic_ns() const {
    if (s_ && AIE_HAS_FIELD(s_, aie_host_services, monotonic_ns) && s_->monotonic_ns)
      return s_->monotonic_ns(s_->host_data);
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
            .count());
  }

 private:
  const aie_host_services* s_ = nullptr;
};

// Each base class has two forms of its call: override exactly one. The plain
// form suits a plugin that looks at one frame; the _frame form also gets the
// frame's index, timestamp and run.
class Enhancer {
 public:
  virtual ~Enhancer() = default;
  // out has in's geometry and format and is host memory: write, never free,
  // resize or re-point it. p holds the create-time parameters with this
  // call's overrides applied.
  virtual void enhance(const aie_image& in, aie_image& out, const Params& p, aie::v1::EnhancerMetrics& metrics) {
    (void)in, (void)out, (void)p, (void)metrics;
    throw std::logic_error("this enhancer overrides neither enhance nor enhance_frame");
  }
  virtual void enhance_frame(const Frame& frame, const aie_image& in, aie_image& out, const Params& p,
                             aie::v1::EnhancerMetrics& metrics) {
    (void)frame;
    enhance(in, out, p, metrics);
  }
};

class Classifier {
 public:
  virtual ~Classifier() = default;
  virtual void classify(const aie_image& in, aie::v1::ClassifierResult& result) {
    (void)in, (void)result;
    throw std::logic_error("this classifier overrides neither classify nor classify_frame");
  }
  virtual void classify_frame(const Frame& frame, const aie_image& in, aie::v1::ClassifierResult& result) {
    (void)frame;
    classify(in, result);
  }
};

class Fusion {
 public:
  virtual ~Fusion() = default;
  virtual void plan(const aie::v1::FrameAssessment& assessment, aie::v1::EnhancementPlan& plan) {
    (void)assessment, (void)plan;
    throw std::logic_error("this fusion plugin overrides neither plan nor plan_frame");
  }
  virtual void plan_frame(const Frame& frame, const aie::v1::FrameAssessment& assessment,
                          aie::v1::EnhancementPlan& plan) {
    (void)frame;
    this->plan(assessment, plan);
  }
};

inline void add_metric(aie::v1::EnhancerMetrics& m, const std::string& name, double value) {
  auto* v = m.add_values();
  v->set_name(name);
  v->set_value(value);
}

namespace detail {

template <typename T, typename = void>
struct has_outputs : std::false_type {};
template <typename T>
struct has_outputs<T, std::void_t<decltype(T::outputs())>> : std::true_type {};

template <typename T, typename = void>
struct has_flags : std::false_type {};
template <typename T>
struct has_flags<T, std::void_t<decltype(T::flags())>> : std::true_type {};

template <class P>
constexpr uint32_t flags_of() {
  if constexpr (has_flags<P>::value) return P::flags();
  return 0;
}

// Whether P overrides one form of its kind's call (a member declared in the
// base has the base's member-pointer type).
template <class P>
constexpr bool overrides_its_call() {
  if constexpr (std::is_base_of_v<Enhancer, P>)
    return !std::is_same_v<decltype(&P::enhance), decltype(&Enhancer::enhance)> ||
           !std::is_same_v<decltype(&P::enhance_frame), decltype(&Enhancer::enhance_frame)>;
  if constexpr (std::is_base_of_v<Classifier, P>)
    return !std::is_same_v<decltype(&P::classify), decltype(&Classifier::classify)> ||
           !std::is_same_v<decltype(&P::classify_frame), decltype(&Classifier::classify_frame)>;
  if constexpr (std::is_base_of_v<Fusion, P>)
    return !std::is_same_v<decltype(&P::plan), decltype(&Fusion::plan)> ||
           !std::is_same_v<decltype(&P::plan_frame), decltype(&Fusion::plan_frame)>;
  return false;
}

template <class P>
struct Instance {
  std::unique_ptr<P> impl;
  Params params;
  Host host;
  std::string error;
  std::string blob;
};

template <class P>
std::unique_ptr<P> construct(const Params& params, const Host& host) {
  if constexpr (std::is_constructible_v<P, const Params&, const Host&>) return std::make_unique<P>(params, host);
  else return std::make_unique<P>(params);
}

inline void copy_error(const std::string& msg, char* error, size_t cap) {
  if (error == nullptr || cap == 0) return;
  const size_t n = msg.size() < cap - 1 ? msg.size() : cap - 1;
  std::memcpy(error, msg.data(), n);
  error[n] = '\0';
}

inline aie_status status_of(const ParamError& e) {
  return e.kind == ParamError::Kind::Range ? AIE_ERR_OUT_OF_RANGE : AIE_ERR_INVALID_ARGUMENT;
}

// Runs f, turning any exception into a status and a message.
template <class F>
aie_status guarded(std::string& error, F&& f) noexcept {
  try {
    f();
    error.clear();
    return AIE_OK;
  } catch (const ParamError& e) {
    error = e.what();
    return status_of(e);
  } catch (const ImageError& e) {
    error = e.what();
    return AIE_ERR_UNSUPPORTED_IMAGE;
  } catch (const std::exception& e) {
    error = e.what();
    return AIE_ERR_INTERNAL;
  } catch (...) {
    error = "unknown exception";
    return AIE_ERR_INTERNAL;
  }
}

inline aie::v1::ParamSet parse_params(const uint8_t* data, size_t size) {
  aie::v1::ParamSet ps;
  if (size > 0 && (data == nullptr || !ps.ParseFromArray(data, static_cast<int>(size))))
    throw ParamError(ParamError::Kind::Unknown, "parameters are not a valid serialized aie.v1.ParamSet");
  return ps;
}

template <class P, aie_plugin_kind K>
struct Table {
  static_assert(overrides_its_call<P>(), "a plugin class overrides its kind's call (e.g. enhance or enhance_frame)");
  static_assert((flags_of<P>() & ~static_cast<uint32_t>(AIE_FLAGS_KNOWN)) == 0, "flags() holds a bit aie/plugin_api.h does not define");

  static const char*& name() { static const char* v = ""; return v; }
  static const char*& version() { static const char* v = ""; return v; }

  static aie_status describe(aie_blob* out) {
    static const std::string bytes = [] {
      aie::v1::PluginDescriptor d;
      d.set_name(name());
      d.set_kind(static_cast<aie::v1::PluginKind>(K));
      d.set_version(version());
      d.set_abi_version(AIE_ABI_VERSION);
      for (const auto& s : P::param_specs()) *d.add_params() = s;
      if constexpr (has_outputs<P>::value)
        for (const auto& o : P::outputs()) d.add_outputs(o);
      return d.SerializeAsString();
    }();
    if (out == nullptr) return AIE_ERR_INVALID_ARGUMENT;
    out->data = reinterpret_cast<const uint8_t*>(bytes.data());
    out->size = bytes.size();
    return AIE_OK;
  }

  static aie_status create_with_host(const uint8_t* params, size_t size, const aie_host_services* host,
                                     aie_instance** out, char* error, size_t cap) {
    if (out == nullptr) {
      copy_error("create: out pointer is NULL", error, cap);
      return AIE_ERR_INVALID_ARGUMENT;
    }
    *out = nullptr;
    std::string msg;
    std::unique_ptr<Instance<P>> inst;
    const aie_status st = guarded(msg, [&] {
      inst = std::make_unique<Instance<P>>();
      inst->host = Host(host);
      inst->params = Params(P::param_specs(), parse_params(params, size), name());
      inst->impl = construct<P>(inst->params, inst->host);
    });
    if (st != AIE_OK) {
      copy_error(msg, error, cap);
      return st;
    }
    *out = reinterpret_cast<aie_instance*>(inst.release());
    return AIE_OK;
  }

  static aie_status create(const uint8_t* params, size_t size, aie_instance** out, char* error, size_t cap) {
    return create_with_host(params, size, nullptr, out, error, cap);
  }

  static void destroy(aie_instance* i) noexcept {
    try {
      delete reinterpret_cast<Instance<P>*>(i);
    } catch (...) {
    }
  }

  static const char* last_error(const aie_instance* i) {
    return i ? reinterpret_cast<const Instance<P>*>(i)->error.c_str() : "instance is NULL";
  }

  static Instance<P>* self(aie_instance* i) { return reinterpret_cast<Instance<P>*>(i); }

  static aie_status classify_frame(aie_instance* i, const aie_frame_context* frame, const aie_image* in,
                                   aie_blob* result) {
    if (i == nullptr || result == nullptr) return AIE_ERR_INVALID_ARGUMENT;
    auto* s = self(i);
    return guarded(s->error, [&] {
      check_image(in, {AIE_PIXEL_BGR8});
      aie::v1::ClassifierResult r;
      s->impl->classify_frame(Frame::from(frame), *in, r);
      s->blob = r.SerializeAsString();
      result->data = reinterpret_cast<const uint8_t*>(s->blob.data());
      result->size = s->blob.size();
    });
  }
  static aie_status classify(aie_instance* i, const aie_image* in, aie_blob* result) {
    return classify_frame(i, nullptr, in, result);
  }

  static aie_status enhance_frame(aie_instance* i, const aie_frame_context* frame, const aie_image* in,
                                  aie_image* out, const uint8_t* ov, size_t ov_size, aie_blob* metrics) {
    if (i == nullptr) return AIE_ERR_INVALID_ARGUMENT;
    auto* s = self(i);
    return guarded(s->error, [&] {
      if (in == nullptr) throw ImageError("input image is NULL");
      check_image(out, {in->format}, "output");
      if (out->width != in->width || out->height != in->height)
        throw ImageError("output image geometry differs from the input's");
      Params p = s->params;
      if (ov_size > 0) p.apply(parse_params(ov, ov_size), name());
      aie::v1::EnhancerMetrics m;
      s->impl->enhance_frame(Frame::from(frame), *in, *out, p, m);
      s->blob = m.SerializeAsString();
      if (metrics != nullptr) {
        metrics->data = reinterpret_cast<const uint8_t*>(s->blob.data());
        metrics->size = s->blob.size();
      }
    });
  }
  static aie_status enhance(aie_instance* i, const aie_image* in, aie_image* out, const uint8_t* ov, size_t ov_size,
                            aie_blob* metrics) {
    return enhance_frame(i, nullptr, in, out, ov, ov_size, metrics);
  }

  static aie_status plan_frame(aie_instance* i, const aie_frame_context* frame, const uint8_t* a, size_t a_size,
                               aie_blob* plan_out) {
    if (i == nullptr || plan_out == nullptr) return AIE_ERR_INVALID_ARGUMENT;
    auto* s = self(i);
    return guarded(s->error, [&] {
      aie::v1::FrameAssessment fa;
      if (a == nullptr || !fa.ParseFromArray(a, static_cast<int>(a_size)))
        throw ParamError(ParamError::Kind::Unknown, "assessment is not a valid serialized aie.v1.FrameAssessment");
      aie::v1::EnhancementPlan pl;
      s->impl->plan_frame(Frame::from(frame), fa, pl);
      s->blob = pl.SerializeAsString();
      plan_out->data = reinterpret_cast<const uint8_t*>(s->blob.data());
      plan_out->size = s->blob.size();
    });
  }
  static aie_status plan(aie_instance* i, const uint8_t* a, size_t a_size, aie_blob* plan_out) {
    return plan_frame(i, nullptr, a, a_size, plan_out);
  }

  static const aie_plugin* entry(const char* n, const char* v, const char* description, uint32_t host_abi) {
    if (host_abi == 0) return nullptr;  // nobody speaks ABI 0
    static const aie_plugin table = [&] {
      name() = n;
      version() = v;
      aie_plugin t{};
      t.abi_version = AIE_ABI_MAJOR;
      t.struct_size = sizeof(aie_plugin);
      t.kind = K;
      t.name = n;
      t.version = v;
      t.description = description;
      t.describe = &describe;
      t.create = &create;
      t.destroy = &destroy;
      t.last_error = &last_error;
      t.abi_minor = AIE_ABI_MINOR;
      t.flags = flags_of<P>();
      t.create_with_host = &create_with_host;
      // The 1.0 call stays filled, so that a host of ABI 1.0 can run the plugin.
      if constexpr (K == AIE_KIND_CLASSIFIER) {
        t.classify = &classify;
        t.classify_frame = &classify_frame;
      }
      if constexpr (K == AIE_KIND_ENHANCER) {
        t.enhance = &enhance;
        t.enhance_frame = &enhance_frame;
      }
      if constexpr (K == AIE_KIND_FUSION) {
        t.plan = &plan;
        t.plan_frame = &plan_frame;
      }
      return t;
    }();
    return &table;
  }
};

}  // namespace detail
}  // namespace aie::sdk

#define AIE_DEFINE_PLUGIN_(CLASS, KIND, NAME, VERSION, DESCRIPTION)                            \
  extern "C" AIE_PLUGIN_EXPORT const aie_plugin* aie_plugin_entry(uint32_t host_abi_version) { \
    return ::aie::sdk::detail::Table<CLASS, KIND>::entry(NAME, VERSION, DESCRIPTION,           \
                                                         host_abi_version);                    \
  }

#define AIE_ENHANCER_PLUGIN(CLASS, NAME, VERSION, DESCRIPTION) \
  AIE_DEFINE_PLUGIN_(CLASS, AIE_KIND_ENHANCER, NAME, VERSION, DESCRIPTION)
#define AIE_CLASSIFIER_PLUGIN(CLASS, NAME, VERSION, DESCRIPTION) \
  AIE_DEFINE_PLUGIN_(CLASS, AIE_KIND_CLASSIFIER, NAME, VERSION, DESCRIPTION)
#define AIE_FUSION_PLUGIN(CLASS, NAME, VERSION, DESCRIPTION) \
  AIE_DEFINE_PLUGIN_(CLASS, AIE_KIND_FUSION, NAME, VERSION, DESCRIPTION)
