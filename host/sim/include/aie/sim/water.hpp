// Underwater image formation (the paper's eq. 3, U = E t + B (1 - t)) with
// physically based, parameterised terms, and the condition presets.
//
// All colour triples are BGR, in linear units; coefficients per metre.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace aie::sim {

struct WaterParams {
  // Beam attenuation c = a + b per channel: absorption a (red strongest) plus
  // scattering b (grey, dominated by suspended particles = turbidity).
  cv::Vec3d absorption{0.05, 0.07, 0.35};  // 1/m, BGR
  double scattering = 0.05;                // 1/m
  // Fraction of scattering that is small-angle (forward): blurs the direct
  // signal instead of removing it. Blur sigma grows with range.
  double forward_fraction = 0.5;
  double forward_blur_px_per_m = 2.0;  // blur sigma (px) per metre per unit of b

  // Daylight entering at the surface, times `ambient_level` (1 = normal pool).
  cv::Vec3d sun{1.0, 1.0, 1.0};
  double ambient_level = 1.0;
  // Artificial light (ROV lamps) next to the camera: cone with cos^n falloff,
  // 1/r^2 spreading and water attenuation on the way out.
  double lamp_power = 0.0;        // radiance scale at 1 m on the axis
  double lamp_cone_exponent = 6;  // cos^n of the angle from the lamp axis
  double lamp_tilt_deg = 8;       // lamp axis tilt below the optical axis (creates uneven light)

  double exposure = 1.0;  // camera gain (linear)
  // Poisson-Gaussian sensor noise on the linear [0,1] signal:
  // variance = shot * signal + read^2.
  double noise_shot = 0.0008;
  double noise_read = 0.004;
  // Marine snow: suspended bright particles per frame (in view).
  int snow_particles = 0;
  double snow_brightness = 0.6;
};

// The four classes of the paper's classifier.
enum class ConditionClass { normal, lowlight, turbid, lowlight_turbid };
const char* class_name(ConditionClass c);

// A condition is described by two strengths in [0, 1]: darkness (0 = normal
// daylight, 1 = black) and turbidity (0 = clear pool, 1 = very turbid) plus the
// water colour. to_params() maps them to physical parameters, so presets,
// random classifier frames and the dynamic condition share one model.
struct Condition {
  double darkness = 0.0;
  double turbidity = 0.0;
  // 0 = blue ocean water, 1 = green coastal water (absorption of blue by CDOM).
  double greenness = 0.3;
  int snow = -1;  // marine-snow particles; -1 = derived from turbidity
  WaterParams to_params() const;
  ConditionClass label() const;
};

// Thresholds used for labels: a frame is "lowlight" when darkness >= this
// and "turbid" when turbidity >= this (half of the mildest preset).
inline constexpr double kLowlightThreshold = 0.25;
inline constexpr double kTurbidThreshold = 0.175;

// Presets: normal, lowlight_A, lowlight_B, lowlight_C, turbid_A, turbid_B,
// turbid_C, lowlight_turbid. Throws std::invalid_argument for other names.
Condition preset(const std::string& name);
std::vector<std::string> preset_names();  // the above plus "dynamic"

// The dynamic condition at a fraction of the run in [0, 1]: smooth transitions
// normal -> lowlight -> lowlight_turbid -> turbid -> normal.
Condition dynamic_condition(double run_fraction);

}  // namespace aie::sim
