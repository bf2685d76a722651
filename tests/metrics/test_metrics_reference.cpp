// Pins UIQM (FUnIE-GAN convention, with its parts) and UCIQE (JOU-UIP) on the
// 83 real images of ../shared/data/reference/metrics_reference_values.csv.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/metrics/metrics.hpp"

namespace {

// Five daylit reference photographs (EUVP's ground truth) that the veil and
// noise tests degrade; a test skips where the shared data is absent.
const std::string kDegradedDir = std::string(AIE_SHARED_DATA_DIR) + "/underwater/EUVP_test/GTr_A/";
constexpr const char* kDegradedImages[] = {"1.jpg", "10.jpg", "11.jpg", "12.jpg", "13.jpg"};

// Scattered light over a [0, 1] float BGR image: I = J t + B (1 - t).
cv::Mat veiled(const cv::Mat& f, double t, const cv::Scalar& water) {
  cv::Mat out;
  cv::Mat(f * t + water * (1 - t)).convertTo(out, CV_8UC3, 255);
  return out;
}

struct Reference {
  std::string file;
  double uicm, uism, uiconm, uiqm, uciqe;
};

std::vector<Reference> load_references(const std::string& csv_path) {
  std::vector<Reference> out;
  std::ifstream in(csv_path);
  std::string line;
  std::getline(in, line);  // header: set,file,H,W,xuelei_uiqm,xuelei_uciqe,funie_*,jou_uciqe
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (f.size() != 11) continue;
    out.push_back({f[1], std::stod(f[6]), std::stod(f[7]), std::stod(f[8]), std::stod(f[9]),
                   std::stod(f[10])});
  }
  return out;
}

// Relative difference, with an absolute floor for values near zero (UIConM
// and UICM can be ~0.005, where 1% is below the reference's printed digits).
double rel_diff(double got, double want, double floor) {
  return std::fabs(got - want) / std::max(std::fabs(want), floor);
}

// The luma the metrics read, unrounded.
cv::Mat luma_of(const cv::Mat& bgr) {
  cv::Mat f, y;
  bgr.convertTo(f, CV_32FC3);
  cv::transform(f, y, cv::Matx13f(0.114f, 0.587f, 0.299f));
  return y;
}

}  // namespace

TEST(MetricsReference, MatchesFunieUiqmAndJouUciqeWithinOnePercent) {
  const std::string root = AIE_SHARED_DATA_DIR;
  const std::string csv = root + "/reference/metrics_reference_values.csv";
  if (!std::ifstream(csv).good()) GTEST_SKIP() << "shared data not found: " << csv;
  const auto refs = load_references(csv);
  ASSERT_EQ(refs.size(), 83u) << "unexpected row count in " << csv;
  int checked = 0;
  double worst[5] = {0, 0, 0, 0, 0};
  for (const auto& r : refs) {
    const std::string path = root + "/reference/../" + r.file;
    const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << "cannot read " << path;
    const auto q = aie::metrics::uiqm(img);
    const double u = aie::metrics::uciqe(img);
    const double d[5] = {rel_diff(q.uicm, r.uicm, 1.0), rel_diff(q.uism, r.uism, 0.1),
                         rel_diff(q.uiconm, r.uiconm, 0.1), rel_diff(q.uiqm, r.uiqm, 0.1),
                         rel_diff(u, r.uciqe, 0.1)};
    for (int i = 0; i < 5; ++i) worst[i] = std::max(worst[i], d[i]);
    EXPECT_LT(d[0], 0.01) << r.file << " uicm " << q.uicm << " vs " << r.uicm;
    EXPECT_LT(d[1], 0.01) << r.file << " uism " << q.uism << " vs " << r.uism;
    EXPECT_LT(d[2], 0.01) << r.file << " uiconm " << q.uiconm << " vs " << r.uiconm;
    EXPECT_LT(d[3], 0.01) << r.file << " uiqm " << q.uiqm << " vs " << r.uiqm;
    EXPECT_LT(d[4], 0.01) << r.file << " uciqe " << u << " vs " << r.uciqe;
    ++checked;
  }
  std::cout << "checked " << checked << " images; worst relative difference uicm " << worst[0]
            << ", uism " << worst[1] << ", uiconm " << worst[2] << ", uiqm " << worst[3]
            << ", uciqe " << worst[4] << "\n";
}

// The fusion plugin reads a low RMS contrast as a veil: on real underwater
// photographs, scattered light I = J t + B (1 - t) lowers the contrast as the
// transmission t falls, and darkening alone (the light level) does not.
TEST(RmsContrast, FallsWithTheVeilAndNotWithTheLightOnRealImages) {
  const std::string& dir = kDegradedDir;
  int measured = 0;
  for (const char* name : kDegradedImages) {
    const cv::Mat img = cv::imread(dir + name, cv::IMREAD_COLOR);
    if (img.empty()) continue;
    ++measured;
    cv::Mat f;
    img.convertTo(f, CV_32FC3, 1.0 / 255);
    double last = aie::metrics::rms_contrast(img);
    EXPECT_GT(last, 0.1) << name;
    for (double t : {0.7, 0.45, 0.25}) {
      const double c = aie::metrics::rms_contrast(veiled(f, t, cv::Scalar(0.55, 0.6, 0.3)));
      EXPECT_LT(c, last) << name << " t " << t;
      last = c;
    }
    EXPECT_LT(last, 0.15) << name << ": a dense veil (t 0.25) leaves less than the fusion plugin's threshold";
    cv::Mat dark;
    img.convertTo(dark, CV_8UC3, 0.25);
    EXPECT_NEAR(aie::metrics::rms_contrast(dark), aie::metrics::rms_contrast(img),
                0.05 * aie::metrics::rms_contrast(img))
        << name;
  }
  if (measured == 0) GTEST_SKIP() << "shared data not found: " << dir;
  EXPECT_EQ(aie::metrics::rms_contrast(cv::Mat(16, 16, CV_8UC3, cv::Scalar::all(0))), 0.0);
  EXPECT_THROW(aie::metrics::rms_contrast(cv::Mat()), std::invalid_argument);
}

// The fusion plugin reads the luma's noise to tell a noisy dark frame, which
// equalising helps, from a clean one: on real underwater photographs with
// known Gaussian noise added to the luma, Immerkaer's estimate finds the
// added sigma over what the scene's texture gives (added in variance, as
// independent noise adds), within 10 %.
TEST(NoiseSigma, FindsTheNoiseAddedToRealImages) {
  const std::string& dir = kDegradedDir;
  int measured = 0;
  for (const char* name : kDegradedImages) {
    cv::Mat grey = cv::imread(dir + name, cv::IMREAD_GRAYSCALE);
    if (grey.empty()) continue;
    ++measured;
    // Darkened to a third (a dark frame's grey levels) and smoothed by 1 px,
    // as a camera that denoises leaves it: the scene without its own noise.
    grey.convertTo(grey, CV_8U, 1.0 / 3);
    cv::GaussianBlur(grey, grey, cv::Size(0, 0), 1.0);
    const double own = aie::metrics::noise_sigma(grey);
    cv::RNG rng(7);
    for (double sigma : {2.0, 4.0, 8.0}) {
      cv::Mat f, noise(grey.size(), CV_32F), noisy;
      grey.convertTo(f, CV_32F);
      rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
      cv::Mat(f + noise).convertTo(noisy, CV_8U);  // rounded and saturated, as a camera's 8 bits
      const double est = aie::metrics::noise_sigma(noisy);
      const double added = std::sqrt(std::max(0.0, est * est - own * own));
      EXPECT_NEAR(added, sigma, 0.1 * sigma) << name << ": own " << own << ", with noise " << est;
    }
  }
  if (measured == 0) GTEST_SKIP() << "shared data not found: " << dir;
}

// The fusion plugin reads a high block contrast on a dark frame as water with
// no veil: on real underwater photographs darkened to a dark frame's light, a
// veil I = J t + B (1 - t) lowers the median 32x32 block contrast as t falls,
// and a uniform pedestal that lifts the mean as much as the veil does lowers
// it less: the veil also divides each block's std by 1/t, the pedestal keeps it.
TEST(BlockContrast, FallsWithTheVeilMoreThanWithAPedestalOnRealImages) {
  const std::string& dir = kDegradedDir;
  int measured = 0;
  for (const char* name : kDegradedImages) {
    const cv::Mat img = cv::imread(dir + name, cv::IMREAD_COLOR);
    if (img.empty()) continue;
    ++measured;
    cv::Mat f, dark;
    img.convertTo(f, CV_32FC3, 0.4 / 255);  // a dark frame's light
    f.convertTo(dark, CV_8UC3, 255);
    const double mean_dark = cv::mean(luma_of(dark))[0];
    double last = aie::metrics::block_contrast(dark);
    EXPECT_GT(last, 0.05) << name;
    for (double t : {0.7, 0.45, 0.25}) {
      const cv::Mat v = veiled(f, t, cv::Scalar(0.35, 0.4, 0.2));
      const double veil = aie::metrics::block_contrast(v);
      EXPECT_LT(veil, last) << name << " t " << t;
      last = veil;
      // The pedestal: the same mean lift on every pixel.
      const double lift = cv::mean(luma_of(v))[0] - mean_dark;
      cv::Mat lifted;
      dark.convertTo(lifted, CV_8UC3, 1.0, lift);
      const double pedestal = aie::metrics::block_contrast(lifted);
      EXPECT_LT(veil, pedestal) << name << " t " << t;
      // What separates them is the veil's factor t on the std.
      EXPECT_NEAR(veil / pedestal, t, 0.15 * t) << name << " t " << t << ": veil " << veil << ", pedestal " << pedestal;
    }
  }
  if (measured == 0) GTEST_SKIP() << "shared data not found: " << dir;
}
