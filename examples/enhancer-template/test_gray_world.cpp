// The plugin alone, loaded through the C ABI as the host loads it.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "aie/plugin_api.h"
#include "aie/sdk/opencv.hpp"
#include "frame.pb.h"

namespace {

const aie_plugin* load() {
  void* h = dlopen(PLUGIN_FILE, RTLD_NOW | RTLD_LOCAL);
  if (!h) return nullptr;
  auto entry = reinterpret_cast<aie_plugin_entry_fn>(dlsym(h, AIE_PLUGIN_ENTRY_SYMBOL));
  return entry ? entry(AIE_ABI_VERSION) : nullptr;
}

}  // namespace

TEST(GrayWorld, EqualisesTheChannelMeansOfATintedFrame) {
  const aie_plugin* p = load();
  ASSERT_NE(p, nullptr) << dlerror();
  ASSERT_EQ(p->abi_version, AIE_ABI_VERSION);
  aie_instance* inst = nullptr;
  char err[256] = {0};
  ASSERT_EQ(p->create(nullptr, 0, &inst, err, sizeof err), AIE_OK) << err;

  cv::Mat in(48, 64, CV_8UC3);
  cv::RNG rng(1);
  rng.fill(in, cv::RNG::UNIFORM, cv::Scalar(120, 100, 20), cv::Scalar(160, 140, 60));  // blue-green cast
  cv::Mat out(in.size(), in.type());
  const aie_image vin = aie::sdk::as_view(in);
  aie_image vout = aie::sdk::as_view(out);
  aie_blob blob{nullptr, 0};
  ASSERT_EQ(p->enhance(inst, &vin, &vout, nullptr, 0, &blob), AIE_OK) << p->last_error(inst);
  const cv::Scalar m = cv::mean(out);
  EXPECT_NEAR(m[0], m[1], 3.0);
  EXPECT_NEAR(m[1], m[2], 3.0);
  aie::v1::EnhancerMetrics metrics;
  ASSERT_TRUE(metrics.ParseFromArray(blob.data, static_cast<int>(blob.size)));
  EXPECT_EQ(metrics.values_size(), 3);

  cv::Mat gray(8, 8, CV_8UC1, cv::Scalar(5));
  cv::Mat gout(gray.size(), gray.type());
  const aie_image vg = aie::sdk::as_view(gray);
  aie_image vgo = aie::sdk::as_view(gout);
  EXPECT_EQ(p->enhance(inst, &vg, &vgo, nullptr, 0, &blob), AIE_ERR_UNSUPPORTED_IMAGE);
  EXPECT_NE(std::string(p->last_error(inst)).find("gray8"), std::string::npos);
  p->destroy(inst);
}
