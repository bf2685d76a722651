#include "aie/sim/water.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aie::sim {

namespace {
double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}
}  // namespace

const char* class_name(ConditionClass c) {
  switch (c) {
    case ConditionClass::normal: return "normal";
    case ConditionClass::lowlight: return "lowlight";
    case ConditionClass::turbid: return "turbid";
    case ConditionClass::lowlight_turbid: return "lowlight_turbid";
  }
  return "normal";
}

WaterParams Condition::to_params() const {
  if (!(darkness >= 0 && darkness <= 1 && turbidity >= 0 && turbidity <= 1 && greenness >= 0 &&
        greenness <= 1))
    throw std::invalid_argument("condition: darkness, turbidity and greenness must be in [0, 1]");
  WaterParams w;
  // Pure-water-like absorption (red strongest); green water absorbs blue more.
  w.absorption = cv::Vec3d(0.04 + 0.30 * greenness, 0.05 + 0.02 * greenness, 0.35 + 0.05 * greenness);
  // Suspended particles: scattering grows faster than linearly with turbidity.
  w.scattering = 0.05 + 1.6 * std::pow(turbidity, 1.3);
  w.forward_fraction = 0.5;
  w.forward_blur_px_per_m = 3.0;
  // Daylight falls with darkness; the ROV lamps come on as it gets dark and
  // dominate at the darkest settings (uneven, cone-shaped lighting).
  w.ambient_level = std::pow(1.0 - darkness, 3.0);
  w.lamp_power = 0.3 * smoothstep(0.15, 0.45, darkness) * (1.0 - darkness);
  w.lamp_cone_exponent = 12.0;
  w.lamp_tilt_deg = 8.0;
  w.exposure = 1.0;
  // Higher analogue gain in the dark: more read noise.
  w.noise_shot = 0.0008;
  w.noise_read = 0.0015 + 0.0025 * darkness;
  w.snow_particles = snow >= 0 ? snow : static_cast<int>(30 + 500 * turbidity);
  w.snow_brightness = 0.5;
  return w;
}

ConditionClass Condition::label() const {
  const bool dark = darkness >= kLowlightThreshold;
  const bool turbid = turbidity >= kTurbidThreshold;
  if (dark && turbid) return ConditionClass::lowlight_turbid;
  if (dark) return ConditionClass::lowlight;
  if (turbid) return ConditionClass::turbid;
  return ConditionClass::normal;
}

Condition preset(const std::string& name) {
  Condition c;
  if (name == "normal") return c;
  if (name == "lowlight_A") { c.darkness = 0.40; return c; }
  if (name == "lowlight_B") { c.darkness = 0.75; return c; }
  if (name == "lowlight_C") { c.darkness = 0.89; return c; }
  if (name == "turbid_A") { c.turbidity = 0.35; c.greenness = 0.5; return c; }
  if (name == "turbid_B") { c.turbidity = 0.6; c.greenness = 0.5; return c; }
  if (name == "turbid_C") { c.turbidity = 0.85; c.greenness = 0.5; return c; }
  if (name == "lowlight_turbid") { c.darkness = 0.7; c.turbidity = 0.5; c.greenness = 0.5; return c; }
  std::string known;
  for (const std::string& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown condition '" + name + "' (known: " + known + ")");
}

std::vector<std::string> preset_names() {
  return {"normal",   "lowlight_A", "lowlight_B", "lowlight_C",      "turbid_A",
          "turbid_B", "turbid_C",   "lowlight_turbid", "dynamic"};
}

Condition dynamic_condition(double f) {
  f = std::clamp(f, 0.0, 1.0);
  // Key conditions at evenly spaced fractions; smooth transitions between them.
  struct Key { double at, darkness, turbidity; };
  static const Key keys[] = {{0.00, 0.0, 0.0},  {0.12, 0.0, 0.0},  {0.30, 0.75, 0.0},
                             {0.45, 0.75, 0.0}, {0.58, 0.7, 0.5},  {0.70, 0.0, 0.6},
                             {0.85, 0.0, 0.6},  {1.00, 0.0, 0.0}};
  Condition c;
  c.greenness = 0.4;
  for (size_t i = 0; i + 1 < sizeof(keys) / sizeof(keys[0]); ++i) {
    if (f > keys[i + 1].at) continue;
    const double s = smoothstep(keys[i].at, keys[i + 1].at, f);
    c.darkness = keys[i].darkness + s * (keys[i + 1].darkness - keys[i].darkness);
    c.turbidity = keys[i].turbidity + s * (keys[i + 1].turbidity - keys[i].turbidity);
    return c;
  }
  return c;
}

}  // namespace aie::sim
