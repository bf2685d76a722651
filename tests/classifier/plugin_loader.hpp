// Loads build/plugins/aquavisnet.so as a user's host would (Boost.DLL,
// symbol aie_plugin_entry) and wraps create/classify/destroy.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include <boost/dll/shared_library.hpp>
#include <opencv2/core.hpp>

#include "aie/plugin_api.h"
#include "aie/sdk/opencv.hpp"
#include "frame.pb.h"
#include "params.pb.h"

namespace aie::test {

inline const aie_plugin& aquavisnet_plugin() {
  static boost::dll::shared_library lib(std::string(AIE_PLUGIN_DIR) + "/aquavisnet.so",
                                        boost::dll::load_mode::rtld_lazy);
  static const aie_plugin* table = lib.get<const aie_plugin*(uint32_t)>("aie_plugin_entry")(AIE_ABI_VERSION);
  if (table == nullptr) throw std::runtime_error("aie_plugin_entry returned NULL");
  return *table;
}

struct CreateResult {
  aie_status status = AIE_OK;
  std::string error;
};

class AquaVisNetInstance {
 public:
  explicit AquaVisNetInstance(const aie::v1::ParamSet& params) {
    const std::string bytes = params.SerializeAsString();
    char err[1024] = {0};
    const aie_plugin& p = aquavisnet_plugin();
    created_.status = p.create(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), &inst_, err, sizeof err);
    created_.error = err;
  }
  ~AquaVisNetInstance() {
    if (inst_) aquavisnet_plugin().destroy(inst_);
  }
  AquaVisNetInstance(const AquaVisNetInstance&) = delete;
  AquaVisNetInstance& operator=(const AquaVisNetInstance&) = delete;

  const CreateResult& created() const { return created_; }
  bool ok() const { return inst_ != nullptr; }

  aie::v1::ClassifierResult classify(const cv::Mat& bgr) {
    const aie_image view = aie::sdk::as_view(bgr);
    aie_blob blob{};
    const aie_status st = aquavisnet_plugin().classify(inst_, &view, &blob);
    if (st != AIE_OK) throw std::runtime_error(std::string("classify failed: ") + aquavisnet_plugin().last_error(inst_));
    aie::v1::ClassifierResult r;
    if (!r.ParseFromArray(blob.data, static_cast<int>(blob.size))) throw std::runtime_error("bad ClassifierResult");
    return r;
  }

 private:
  aie_instance* inst_ = nullptr;
  CreateResult created_;
};

inline aie::v1::ParamSet params_with(std::initializer_list<aie::v1::Param> list) {
  aie::v1::ParamSet ps;
  for (const auto& p : list) *ps.add_params() = p;
  return ps;
}
inline aie::v1::Param text(const std::string& name, const std::string& v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_text(v);
  return p;
}
inline aie::v1::Param integer(const std::string& name, int64_t v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_integer(v);
  return p;
}
inline aie::v1::Param number(const std::string& name, double v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_number(v);
  return p;
}

}  // namespace aie::test
