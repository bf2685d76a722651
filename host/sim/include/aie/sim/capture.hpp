// What varies between cameras, lamps and recordings but not between the four
// water classes, for classifier training sets that must carry over to water
// and cameras the model was not trained on: how fast daylight fades with
// depth, the lamp's power, cone and aim, the camera's gain, read noise, black
// level, lens blur, vignetting and compression; and the paper's water model
// applied to real photographs, so that real scene content is seen through the
// same physics (and the same class definitions) as the simulator's frames.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "aie/sim/water.hpp"

namespace aie::sim {

// One draw of the nuisance factors. Neutral values leave a render as it was.
struct CaptureVariation {
  double daylight_falloff = 3.0;  // ambient light = (1 - darkness)^this (the presets' 3)
  double lamp_gain = 1.0;         // times the condition's lamp power
  double lamp_cone_exponent = 12.0;
  double lamp_tilt_deg = 8.0;
  double exposure = 1.0;          // camera gain
  double read_noise_gain = 1.0;   // times the condition's read noise
  double black_level = 0.0;       // lifted blacks (sensor offset, flare), fraction of full scale
  double lens_blur_px = 0.0;      // Gaussian sigma of the optics, px at 640x480
  double vignetting = 0.0;        // light lost at the corners (0 none, 0.4 = 40%)
  int jpeg_quality = 0;           // 0: none; else re-encoded at this quality (recording compression)
  // The camera's processing after the sensor (draw_camera_path): a grey-world
  // auto white balance of this strength in linear light (0 none, 1 a neutral
  // mean, above 1 over-corrected towards red), then these per-channel (BGR)
  // gains (a white-balance preset that does not match the light).
  double white_balance = 0.0;
  double wb_gain[3] = {1.0, 1.0, 1.0};
  // A sensor's black offset at unit gain (fraction of full scale), raised by
  // the gain a camera gives a dim frame (its mean brought towards 0.35 of full
  // scale, x1-8): the pedestal it leaves is a larger share of a dark frame's
  // signal than of a bright one's. The larger of it and black_level applies.
  double dark_offset = 0.0;
};

// The pedestal apply_capture puts on a frame whose mean (encoded, 0-1, before
// the pedestal) is `mean`: the larger of black_level and dark_offset times the
// dim frame's gain, at most 10% of full scale.
double pedestal_for_mean(const CaptureVariation& variation, double mean);

// Draws the factors from ranges wide enough to cover other cameras and lamps
// (host/sim/README.md, "Classifier sets that carry over").
CaptureVariation draw_capture_variation(std::uint64_t seed);

// Adds the camera's processing path to a drawn variation: on half of the
// frames an auto white balance (strength 0.3-1.4), per-channel gains of
// x0.8-1.25 on all, on half of the frames a black pedestal of up to 7.5%
// (analogue video's setup level, lens flare) in place of the black level,
// and on 60% a sensor black offset of 0.4-2% that the dim frame's gain
// raises (dark_offset). Its own random stream, so the other factors stay as
// draw_capture_variation drew them, and the earlier draws of this stream
// come first, so that a frame without the offset is as it was. Without
// flat_pedestal the flat pedestal is still drawn (the stream stays the same)
// but not applied.
void draw_camera_path(std::uint64_t seed, CaptureVariation& variation, bool flat_pedestal = true);

// The condition's water parameters with the variation's light, lamp and
// sensor applied.
WaterParams vary_water(const Condition& condition, const CaptureVariation& variation);

// White balance, black level, vignetting, lens blur and compression on a
// rendered 8-bit BGR frame.
void apply_capture(cv::Mat& bgr, const CaptureVariation& variation);

// A real photograph (8-bit BGR, taken as the scene's radiance in clear water
// under daylight) seen through `condition`'s water, light and sensor: each row
// at a range growing towards the top of the frame (a seabed seen obliquely,
// near_m at the bottom row, far_m at the top), per-channel beam attenuation
// and the backscattered veil of eq. (3), daylight falling with darkness, the
// lamp's cone and inverse-square fall-off, forward-scatter blur,
// Poisson-Gaussian noise, gamma and 8-bit output. Throws std::invalid_argument
// for an empty or non-BGR8 photo or ranges that are not 0 < near <= far.
cv::Mat photo_in_water(const cv::Mat& photo_bgr8, const Condition& condition, const CaptureVariation& variation,
                       double near_m, double far_m, std::uint64_t noise_seed);

}  // namespace aie::sim
