#include "fusion_strategy.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace aie::fusion {

double ramp(double v, double lo, double hi) {
  if (hi <= lo) return v >= hi ? 1.0 : 0.0;
  return std::clamp((v - lo) / (hi - lo), 0.0, 1.0);
}

namespace {

void add_number(aie::v1::Step& s, const std::string& name, double v) {
  auto* p = s.add_params();
  p->set_name(name);
  p->set_number(v);
}

void add_integer(aie::v1::Step& s, const std::string& name, int64_t v) {
  auto* p = s.add_params();
  p->set_name(name);
  p->set_integer(v);
}

// A SUB-CLAHE step: the same clip factor on all three channels, a square grid
// and a Gaussian pre-smoothing.
aie::v1::Step equaliser_step(const StrategyConfig& c, double beta, int grid, double sigma, std::ostringstream& why) {
  aie::v1::Step s;
  s.set_plugin(c.lowlight_enhancer);
  for (const char* ch : {"beta_b", "beta_g", "beta_r"}) add_number(s, ch, beta);
  add_integer(s, "grid_cols", grid);
  add_integer(s, "grid_rows", grid);
  add_number(s, "denoise_sigma", sigma);
  why << "beta " << beta << ", grid " << grid << "x" << grid << ", denoise " << sigma;
  return s;
}

// Darker frames get a higher clip threshold on all three channels and a
// finer grid (more local contrast); brighter ones the opposite, to keep
// noise down (section 4.4).
// held: the grid of the previous plan, kept while the ramp's value stays
// within kGridHysteresis of it (then updated), so that a level sitting at a
// rounding boundary does not switch the grid from frame to frame.
constexpr double kGridHysteresis = 0.8;

aie::v1::Step lowlight_step(const StrategyConfig& c, double brightness, std::ostringstream& why,
                            std::optional<int>* held = nullptr) {
  const double lit = ramp(brightness, c.brightness_dark, c.brightness_bright);  // 0 dark .. 1 bright
  const double beta = c.beta_max - lit * (c.beta_max - c.beta_min);
  const double exact = c.grid_max - lit * (c.grid_max - c.grid_min);
  int grid = static_cast<int>(std::lround(exact));
  if (held != nullptr) {
    if (*held && std::abs(exact - **held) < kGridHysteresis) grid = **held;
    *held = grid;
  }
  const double sigma = c.denoise_max - lit * (c.denoise_max - c.denoise_min);
  why << "brightness " << brightness << " -> ";
  return equaliser_step(c, beta, grid, sigma, why);
}

// Blurrier frames (low UISM) get more haze removed and more detail gain;
// sharp ones keep more of the image (section 4.4).
aie::v1::Step turbid_step(const StrategyConfig& c, double uism, std::ostringstream& why) {
  const double clear = ramp(uism, c.uism_turbid, c.uism_clear);  // 0 turbid .. 1 clear
  const double omega = c.omega_max - clear * (c.omega_max - c.omega_min);
  const double clarity = c.clarity_max - clear * (c.clarity_max - c.clarity_min);
  const double sigma = c.dehaze_denoise_max - clear * (c.dehaze_denoise_max - c.dehaze_denoise_min);
  aie::v1::Step s;
  s.set_plugin(c.turbid_enhancer);
  add_number(s, "omega", omega);
  add_number(s, "clarity", clarity);
  add_number(s, "denoise_sigma", sigma);
  why << "UISM " << uism << " -> omega " << omega << ", clarity " << clarity << ", denoise " << sigma;
  return s;
}

// The contrast left low by dehazing, equalised gently (fixed, mild settings:
// the frame is not dark, so the low-light ramp does not apply).
aie::v1::Step after_dehaze_step(const StrategyConfig& c, std::ostringstream& why) {
  why << "equalise: ";
  return equaliser_step(c, c.after_dehaze_beta, 8, c.after_dehaze_denoise, why);
}

}  // namespace

namespace {

// The classifier's probability that the frame has the degradation its label
// claims: the sum over the labels that include it (`single` and
// lowlight_turbid). Without probabilities, the label's word.
double probability_of(const aie::v1::FrameAssessment& a, const char* single) {
  if (a.probabilities_size() == 0) return 1.0;
  double p = 0;
  for (const auto& c : a.probabilities())
    if (c.label() == single || c.label() == "lowlight_turbid") p += c.probability();
  return p;
}

}  // namespace

Levels& LevelSmoother::update(uint64_t run_id, double timestamp, const aie::v1::ImageMetrics& m) {
  const bool restart = !started_ || run_id != run_ || !(timestamp > t_) || tau_ <= 0;
  const double keep = restart ? 0.0 : std::exp(-(timestamp - t_) / tau_);
  auto follow = [&](std::optional<double>& level, bool has, double v) {
    if (!has) return;  // an unmeasured frame leaves the level where it was
    level = level && !restart ? keep * *level + (1.0 - keep) * v : v;
  };
  if (restart) level_ = Levels{};
  follow(level_.brightness, m.has_brightness(), m.brightness());
  follow(level_.uism, m.has_uism(), m.uism());
  started_ = true;
  run_ = run_id;
  t_ = timestamp;
  return level_;
}

void plan_frame(const StrategyConfig& c, const aie::v1::FrameAssessment& a, aie::v1::EnhancementPlan& plan,
                Levels* levels) {
  const std::string& label = a.label();
  const bool label_dark = label == "lowlight" || label == "lowlight_turbid";
  const bool label_turbid = label == "turbid" || label == "lowlight_turbid";
  if (!label_dark && !label_turbid && label != "normal")
    throw std::invalid_argument("fusion: unknown label '" + label +
                                "' (expected normal, lowlight, turbid or lowlight_turbid)");
  if (label_dark && !a.metrics().has_brightness())
    throw std::invalid_argument("fusion: a " + label + " frame needs its average brightness measured");
  if (label_turbid && !a.metrics().has_uism())
    throw std::invalid_argument("fusion: a " + label + " frame needs its UISM measured");

  // Each degradation the label claims, kept only where the evidence backs it
  // (docs/design/0003-fusion-plan-lighter-than-label.md).
  std::ostringstream veto;
  bool dark = label_dark, turbid = label_turbid;
  if (dark) {
    const double p = probability_of(a, "lowlight");
    if (p < c.min_confidence) {
      dark = false;
      veto << "not dark: P(dark) " << p << " < " << c.min_confidence << "; ";
    } else if (a.metrics().brightness() >= c.dark_max_brightness) {
      dark = false;
      veto << "not dark: brightness " << a.metrics().brightness() << " >= " << c.dark_max_brightness << "; ";
    }
  }
  if (turbid) {
    const double p = probability_of(a, "turbid");
    if (p < c.min_confidence) {
      turbid = false;
      veto << "not turbid: P(turbid) " << p << " < " << c.min_confidence << "; ";
    } else if (!dark && a.metrics().has_contrast() && a.metrics().contrast() >= c.turbid_max_contrast) {
      turbid = false;
      veto << "not turbid: contrast " << a.metrics().contrast() << " >= " << c.turbid_max_contrast << "; ";
    }
  }
  // Where the turbidity check leaves a dark frame to its label, the block
  // contrast reads the veil without the lamp's spot (off at 1).
  if (turbid && dark && c.dark_turbid_max_block_contrast < 1.0 && a.metrics().has_block_contrast() &&
      a.metrics().block_contrast() > c.dark_turbid_max_block_contrast) {
    turbid = false;
    veto << "not turbid: block contrast " << a.metrics().block_contrast() << " > "
         << c.dark_turbid_max_block_contrast << "; ";
  }
  // After the turbidity check, which reads a dark frame's contrast as the
  // lamp's and so must still see the frame as dark: a clean dark frame keeps
  // its dehazing and loses only the equalisation.
  if (dark && c.dark_min_noise > 0 && a.metrics().has_noise() && a.metrics().noise() < c.dark_min_noise) {
    dark = false;
    veto << "not equalised: noise " << a.metrics().noise() << " < " << c.dark_min_noise << "; ";
  }
  // The parameters follow the (smoothed) levels; the checks above, the frame.
  const double brightness =
      levels && levels->brightness ? *levels->brightness : a.metrics().brightness();
  const double uism = levels && levels->uism ? *levels->uism : a.metrics().uism();
  std::optional<int>* held_grid = levels ? &levels->grid : nullptr;
  std::ostringstream why;
  why << label << ": " << veto.str();
  if (!dark && !turbid) {
    why << "no enhancement";
  } else if (dark && !turbid) {
    *plan.add_stages()->mutable_step() = lowlight_step(c, brightness, why, held_grid);
  } else if (turbid && !dark) {
    *plan.add_stages()->mutable_step() = turbid_step(c, uism, why);
    if (c.equalise_after_dehaze) {
      why << "; then ";
      *plan.add_stages()->mutable_step() = after_dehaze_step(c, why);
    }
  } else if (c.combined == "parallel") {
    auto* g = plan.add_stages()->mutable_parallel();
    g->set_method(aie::v1::MAX_CONTRAST);
    const double darkness = 1.0 - ramp(brightness, c.brightness_dark, c.brightness_bright);
    const double turbidity = 1.0 - ramp(uism, c.uism_turbid, c.uism_clear);
    auto* b1 = g->add_branches();
    *b1->add_steps() = lowlight_step(c, brightness, why, held_grid);
    b1->set_weight(0.25 + darkness);
    why << "; ";
    auto* b2 = g->add_branches();
    *b2->add_steps() = turbid_step(c, uism, why);
    b2->set_weight(0.25 + turbidity);
    why << "; parallel, weights " << b1->weight() << "/" << b2->weight();
  } else {
    // Serial: lift the veil first, so the equalisation does not amplify it.
    *plan.add_stages()->mutable_step() = turbid_step(c, uism, why);
    why << "; then ";
    *plan.add_stages()->mutable_step() = lowlight_step(c, brightness, why, held_grid);
  }
  plan.set_reason(why.str());
}

}  // namespace aie::fusion
