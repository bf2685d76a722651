// Deterministic test scenes and the simple, known water model the classifier
// tests degrade them with (the simulator's physical model is richer; this one
// only has to make the four classes unambiguous).
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace aie::test {

// A textured, coloured "seafloor": smoothed noise plus a few shapes.
inline cv::Mat synthetic_scene(uint64_t seed, cv::Size size = {320, 240}) {
  cv::RNG rng(seed);
  cv::Mat noise(size, CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(30), cv::Scalar::all(230));
  cv::Mat img;
  cv::GaussianBlur(noise, img, cv::Size(0, 0), 3.0);
  for (int i = 0; i < 12; ++i) {
    const cv::Point c(rng.uniform(0, size.width), rng.uniform(0, size.height));
    const cv::Scalar colour(rng.uniform(40, 255), rng.uniform(40, 255), rng.uniform(40, 255));
    cv::circle(img, c, rng.uniform(5, 40), colour, cv::FILLED, cv::LINE_AA);
  }
  return img;
}

// Known water model, its strengths drawn from `seed`: turbidity blends
// towards a blue-green veiling light A with transmission t in [0.25, 0.5]
// (I = J t + A (1 - t)); low light scales radiance by a light level in
// [0.1, 0.3] and adds sensor noise.
inline cv::Mat degrade(const cv::Mat& bgr, const std::string& label, uint64_t seed = 1) {
  cv::RNG strength(seed * 7919 + 17);
  cv::Mat f;
  bgr.convertTo(f, CV_32FC3, 1.0 / 255.0);
  const bool turbid = label == "turbid" || label == "lowlight_turbid";
  const bool dark = label == "lowlight" || label == "lowlight_turbid";
  if (turbid) {
    const double t = strength.uniform(0.25, 0.5);
    const double green = strength.uniform(0.0, 1.0);
    f = f * t + cv::Scalar(0.62 + 0.1 * (1 - green), 0.66 + 0.08 * green, 0.5) * (1.0 - t);
  }
  if (dark) {
    f = f * strength.uniform(0.1, 0.3);
    cv::Mat n(f.size(), CV_32FC3);
    cv::RNG rng(seed);
    rng.fill(n, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(0.01));
    f += n;
  }
  cv::Mat out;
  f.convertTo(out, CV_8UC3, 255.0);
  return out;
}

}  // namespace aie::test
