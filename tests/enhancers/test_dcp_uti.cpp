// dcp_uti through the C ABI, on a hazy image made by equation (3) from a
// known clear image with known t and B.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "aie/metrics/metrics.hpp"
#include "plugin_abi.hpp"

using aie::test::AbiInstance;
using aie::test::params;

namespace {

aie::host::PluginLibraryPtr plugin() { return aie::test::built_plugin("dcp_uti"); }

const cv::Vec3d kWater(190, 160, 70);  // B, G, R: blue-green water light
constexpr int kStripWidth = 40;        // open water on the left of the 320-px scene

// A clear underwater-like scene: textured blue and green, little red, so its
// dark channel is near 0 (the prior holds).
cv::Mat clear_scene(int w, int h) {
  cv::Mat img(h, w, CV_8UC3);
  cv::RNG rng(21);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double s = 0.5 + 0.3 * std::sin(x * 0.09) * std::cos(y * 0.07) + 0.15 * std::sin((x - y) * 0.031);
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(220 * s + rng.gaussian(6)),
                                          cv::saturate_cast<uint8_t>(200 * (1 - s) + 30 + rng.gaussian(6)),
                                          cv::saturate_cast<uint8_t>(40 * s * s + rng.gaussian(3)));
    }
  return img;
}

// Transmission: a strip of open water (t = 0.03) on the left, then rising from 0.2 to 0.95.
cv::Mat transmission(int w, int h) {
  cv::Mat t(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      t.at<float>(y, x) = x < kStripWidth ? 0.03f : static_cast<float>(0.2 + 0.75 * (x - kStripWidth) / (w - kStripWidth));
  return t;
}

// Equation (3): U = E t + B (1 - t).
cv::Mat haze(const cv::Mat& clear, const cv::Mat& t, const cv::Vec3d& b) {
  cv::Mat u(clear.size(), CV_8UC3);
  for (int y = 0; y < clear.rows; ++y)
    for (int x = 0; x < clear.cols; ++x) {
      const float tx = t.at<float>(y, x);
      for (int c = 0; c < 3; ++c)
        u.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uint8_t>(clear.at<cv::Vec3b>(y, x)[c] * tx + b[c] * (1 - tx));
    }
  return u;
}

struct Synthetic {
  cv::Mat clear, hazy;
};

Synthetic synthetic(bool with_white_object) {
  const int w = 320, h = 240;
  Synthetic s;
  s.clear = clear_scene(w, h);
  cv::Mat t = transmission(w, h);
  if (with_white_object) {
    // A white object (or a lamp) close to the camera: t = 1, brighter than the water.
    const cv::Rect box(250, 90, 40, 40);
    s.clear(box).setTo(cv::Scalar(255, 255, 255));
    t(box).setTo(1.0f);
  }
  s.hazy = haze(s.clear, t, kWater);
  return s;
}

}  // namespace

TEST(DcpUti, DescribesItsParametersWithRanges) {
  const auto d = plugin()->descriptor();
  EXPECT_EQ(d.name(), "dcp_uti");
  std::map<std::string, aie::v1::ParamSpec> specs;
  for (const auto& p : d.params()) specs[p.name()] = p;
  for (const char* n : {"patch_size", "omega", "t0", "clarity", "refine_radius", "refine_eps"}) {
    ASSERT_TRUE(specs.count(n)) << n;
    EXPECT_TRUE(specs[n].has_min() && specs[n].has_max()) << n;
  }
  EXPECT_DOUBLE_EQ(specs["omega"].default_value().number(), 0.95);
}

TEST(DcpUti, RefusesOutOfRangeParametersAtCreate) {
  std::string err;
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"omega", 1.2}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_NE(err.find("omega"), std::string::npos) << err;
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"t0", 0.0}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"patch_size", 1}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"clarity", -1}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"refine_eps", 0}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"refine_radius", 500}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"haze", 1}}), &err), AIE_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"omega", 0.8}, {"clarity", 1.0}}), &err), AIE_OK) << err;
}

TEST(DcpUti, RecoversBackgroundLightAndRaisesPsnr) {
  const Synthetic s = synthetic(false);
  AbiInstance inst(plugin(), params({{"clarity", 0.0}}));  // pure restoration, no detail gain
  const auto r = inst.enhance(s.hazy);
  ASSERT_EQ(r.status, AIE_OK) << r.error;
  EXPECT_NEAR(r.metrics.at("background_b"), kWater[0], 8.0);
  EXPECT_NEAR(r.metrics.at("background_g"), kWater[1], 8.0);
  EXPECT_NEAR(r.metrics.at("background_r"), kWater[2], 8.0);
  // PSNR where the scene is recoverable (t >= 0.2; the open-water strip has
  // t = 0.03, below the floor t0, and is restored only partly by design).
  const cv::Rect scene_part(kStripWidth, 0, s.clear.cols - kStripWidth, s.clear.rows);
  const double before = cv::PSNR(s.hazy(scene_part), s.clear(scene_part));
  const double after = cv::PSNR(r.image(scene_part), s.clear(scene_part));
  std::cout << "PSNR against the clear image (t >= 0.2): hazy " << before << " dB, restored " << after
            << " dB; whole image " << cv::PSNR(s.hazy, s.clear) << " -> " << cv::PSNR(r.image, s.clear) << "\n";
  EXPECT_GT(after, before + 12.0);
  EXPECT_GT(cv::PSNR(r.image, s.clear), cv::PSNR(s.hazy, s.clear) + 4.0);
  EXPECT_GT(r.metrics.at("mean_transmission"), 0.1);
  EXPECT_LT(r.metrics.at("mean_transmission"), 1.0);
  // With the default clarity gain the image is still much closer than the hazy one.
  AbiInstance defaults(plugin());
  const auto d = defaults.enhance(s.hazy);
  ASSERT_EQ(d.status, AIE_OK) << d.error;
  EXPECT_GT(cv::PSNR(d.image(scene_part), s.clear(scene_part)), before + 8.0);
  const auto detail = [](const cv::Mat& bgr) {  // mean |Laplacian| of the gray image
    cv::Mat gray, lap;
    cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
    cv::Laplacian(gray, lap, CV_32F);
    return cv::mean(cv::abs(lap))[0];
  };
  EXPECT_GT(detail(d.image), 1.2 * detail(r.image)) << "clarity should add detail";
}

TEST(DcpUti, PreSmoothingKeepsSensorNoiseFromBeingAmplifiedByTheRecovery) {
  // Sensor noise is added after the water (the camera sees the hazy scene);
  // E = (U - B) / t + B multiplies it by 1/t, up to 5x here.
  const Synthetic s = synthetic(false);
  cv::Mat noise(s.hazy.size(), CV_16SC3), noisy;
  cv::RNG rng(3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4);
  s.hazy.convertTo(noisy, CV_16SC3);
  noisy += noise;
  noisy.convertTo(noisy, CV_8UC3);
  const cv::Rect scene_part(kStripWidth, 0, s.clear.cols - kStripWidth, s.clear.rows);
  AbiInstance raw(plugin(), params({{"clarity", 0.0}}));
  AbiInstance smoothed(plugin(), params({{"clarity", 0.0}, {"denoise_sigma", 1.5}}));
  const auto a = raw.enhance(noisy);
  const auto b = smoothed.enhance(noisy);
  ASSERT_EQ(a.status, AIE_OK) << a.error;
  ASSERT_EQ(b.status, AIE_OK) << b.error;
  const double psnr_raw = cv::PSNR(a.image(scene_part), s.clear(scene_part));
  const double psnr_smoothed = cv::PSNR(b.image(scene_part), s.clear(scene_part));
  std::cout << "noisy hazy image restored: PSNR " << psnr_raw << " dB without pre-smoothing, " << psnr_smoothed
            << " dB with sigma 1.5\n";
  EXPECT_GT(psnr_smoothed, psnr_raw + 2.0);
  EXPECT_NEAR(b.metrics.at("background_g"), kWater[1], 8.0);
  std::string err;
  EXPECT_EQ(AbiInstance::try_create(plugin(), params({{"denoise_sigma", 3.5}}), &err), AIE_ERR_OUT_OF_RANGE);
  EXPECT_NE(err.find("denoise_sigma"), std::string::npos) << err;
}

TEST(DcpUti, ChromaticCheckDoesNotTakeAWhiteObjectForTheWater) {
  const Synthetic s = synthetic(true);
  AbiInstance checked(plugin(), params({{"clarity", 0.0}}));
  const auto r = checked.enhance(s.hazy);
  ASSERT_EQ(r.status, AIE_OK) << r.error;
  EXPECT_NEAR(r.metrics.at("background_b"), kWater[0], 10.0);
  EXPECT_NEAR(r.metrics.at("background_g"), kWater[1], 10.0);
  EXPECT_NEAR(r.metrics.at("background_r"), kWater[2], 10.0);
  EXPECT_GT(r.metrics.at("background_rejected"), 0.0);
  // Plain He et al. selection takes the white object.
  auto plain_params = params({{"clarity", 0.0}});
  aie::test::with_flag(plain_params, "chromatic_check", false);
  AbiInstance plain(plugin(), plain_params);
  const auto p = plain.enhance(s.hazy);
  ASSERT_EQ(p.status, AIE_OK) << p.error;
  EXPECT_GT(p.metrics.at("background_r"), 200.0) << "the unchecked rule should pick the white object";
  const cv::Rect scene_part(kStripWidth, 0, s.clear.cols - kStripWidth, s.clear.rows);
  EXPECT_GT(cv::PSNR(r.image(scene_part), s.clear(scene_part)),
            cv::PSNR(p.image(scene_part), s.clear(scene_part)) + 3.0);
}

TEST(DcpUti, PerCallOverridesChangeTheResult) {
  const Synthetic s = synthetic(false);
  AbiInstance inst(plugin());
  const auto strong = inst.enhance(s.hazy, params({{"omega", 0.95}}));
  const auto weak = inst.enhance(s.hazy, params({{"omega", 0.6}}));
  ASSERT_EQ(strong.status, AIE_OK);
  ASSERT_EQ(weak.status, AIE_OK);
  EXPECT_GT(weak.metrics.at("mean_transmission"), strong.metrics.at("mean_transmission"));
  EXPECT_EQ(inst.enhance(s.hazy, params({{"omega", 0.3}})).status, AIE_ERR_OUT_OF_RANGE);
}

TEST(DcpUti, RefusesImagesItCannotTakeWithAClearError) {
  AbiInstance inst(plugin());
  const auto check = [&](const cv::Mat& img, const std::string& expect) {
    const auto r = inst.enhance(img);
    EXPECT_EQ(r.status, AIE_ERR_UNSUPPORTED_IMAGE) << expect;
    EXPECT_NE(r.error.find(expect), std::string::npos) << r.error;
  };
  check(cv::Mat(), "empty");
  check(cv::Mat(1, 1, CV_8UC3, cv::Scalar(9, 9, 9)), "too small");
  check(cv::Mat(64, 64, CV_8UC1, cv::Scalar(9)), "gray8");
  check(cv::Mat(64, 64, CV_16UC1, cv::Scalar(9)), "gray16");
  check(cv::Mat(64, 64, CV_8UC4, cv::Scalar(9, 9, 9, 9)), "bgra8");
}

TEST(DcpUti, HandlesOddSizesAndFlatFramesWithoutNaN) {
  AbiInstance inst(plugin());
  for (const cv::Mat& img : {clear_scene(101, 77), cv::Mat(60, 80, CV_8UC3, cv::Scalar::all(0)),
                             cv::Mat(60, 80, CV_8UC3, cv::Scalar::all(255)),
                             cv::Mat(9, 13, CV_8UC3, cv::Scalar(200, 150, 40))}) {
    const auto r = inst.enhance(img);
    ASSERT_EQ(r.status, AIE_OK) << r.error;
    EXPECT_EQ(r.image.size(), img.size());
    for (const auto& [name, value] : r.metrics) EXPECT_TRUE(std::isfinite(value)) << name;
  }
  const auto black = inst.enhance(cv::Mat(60, 80, CV_8UC3, cv::Scalar::all(0)));
  EXPECT_EQ(cv::countNonZero(black.image.reshape(1)), 0) << "black stays black";
  const auto white = inst.enhance(cv::Mat(60, 80, CV_8UC3, cv::Scalar::all(255)));
  EXPECT_EQ(cv::countNonZero(white.image.reshape(1) != 255), 0) << "white stays white";
}
