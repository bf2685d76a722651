// The serial-parallel fusion strategy of the paper's section 4.4, as plain
// C++ (the plugin wrapper is plugin.cpp): from a frame's label and measured
// brightness / UISM to an enhancement plan with adapted parameters.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "frame.pb.h"
#include "plan.pb.h"

namespace aie::fusion {

struct StrategyConfig {
  std::string lowlight_enhancer = "clahe_sub";
  std::string turbid_enhancer = "dcp_uti";
  // Brightness (aie::metrics::average_brightness, normal scene ~2.0) between
  // which the SUB-CLAHE parameters are interpolated.
  double brightness_dark = 0.2, brightness_bright = 1.2;
  double beta_min = 0.005, beta_max = 0.03;  // clip factor at bright .. dark
  int grid_min = 8, grid_max = 16;           // tiles per side at bright .. dark
  // Pre-smoothing (px) before equalisation at bright .. dark: equalising a
  // dark frame amplifies sensor noise, and features then lock onto noise.
  double denoise_min = 0.8, denoise_max = 2.0;
  // UISM (FUnIE convention) between which the DCP-UTI parameters are interpolated.
  double uism_turbid = 1.5, uism_clear = 5.5;
  double omega_min = 0.80, omega_max = 0.95;      // haze removed at clear .. turbid
  double clarity_min = 0.2, clarity_max = 1.5;    // detail gain at clear .. turbid
  // Pre-smoothing (px) before DCP-UTI at clear .. turbid: the recovery divides
  // by t, so it amplifies sensor noise most where the water is thickest.
  double dehaze_denoise_min = 0.5, dehaze_denoise_max = 1.5;
  // After DCP-UTI on a turbid frame, SUB-CLAHE with this clip factor, an 8x8
  // grid and this pre-smoothing (px): dehazing restores the colour balance but
  // leaves the contrast low. equalise_after_dehaze = false keeps the paper's
  // DCP-UTI-only plan.
  bool equalise_after_dehaze = true;
  double after_dehaze_beta = 0.01, after_dehaze_denoise = 1.0;
  // lowlight_turbid: "serial" (turbid enhancer, then low-light enhancer) or
  // "parallel" (both on the frame, fused by local contrast with weights from
  // how dark and how turbid it is).
  std::string combined = "serial";
  // What a label must be backed by before its enhancer runs (README, "When
  // the plan is lighter than the label"): a classifier that has not seen the
  // water can be sure and wrong, and enhancing a frame that needs nothing
  // costs the SLAM accuracy. A degradation is treated only when
  //  - the classifier's probability of it (lowlight + lowlight_turbid for
  //    dark, turbid + lowlight_turbid for turbid) reaches min_confidence, and
  //  - the frame's own measurement agrees: dark needs a brightness under
  //    dark_max_brightness; turbid, on a frame that is not dark, an RMS
  //    contrast under turbid_max_contrast (a veil lowers the contrast; in the
  //    dark the lamp's spot sets it, so there the label decides).
  //  - a dark frame is equalised only where its luma's noise (Immerkaer's
  //    estimate, grey levels) reaches dark_min_noise: equalising pays on a
  //    noisy dark frame and is neutral to harmful on a clean one. It removes
  //    only the darkness treatment; a dark turbid frame is still dehazed.
  //  - a dark frame is dehazed only where its median 32x32 block contrast
  //    (aie::metrics::block_contrast) is at most dark_turbid_max_block_contrast:
  //    small blocks do not see the lamp's spot, and a veil lowers their
  //    contrast where a camera's black pedestal barely does. It removes only
  //    the turbidity treatment; the frame keeps its darkness treatment.
  // A measurement the host did not send vetoes nothing. 0 / 4 / 1 / 0 / 1
  // turn the checks off.
  double min_confidence = 0.5;
  double dark_max_brightness = 1.45;
  double turbid_max_contrast = 0.15;
  double dark_min_noise = 0.0;
  double dark_turbid_max_block_contrast = 1.0;
};

// 0 at `lo`, 1 at `hi`, clamped.
double ramp(double v, double lo, double hi);

// The brightness and UISM the parameters (beta, grid, pre-smoothing; omega,
// clarity, pre-smoothing; branch weights) are derived from, where they are
// not the frame's own: smoothed over time. The checks of whether a label is
// backed still read the frame's own measurements.
// grid is the SUB-CLAHE grid of the last plan that had one: an integer that
// a level near a rounding boundary would otherwise switch every frame, it is
// kept until the level has moved 0.8 tile from it (plan_frame updates it).
struct Levels {
  std::optional<double> brightness, uism;
  std::optional<int> grid;
};

// Fills `plan`; throws std::invalid_argument for an unknown label or a
// missing measurement the plan needs. levels == nullptr: the frame's own
// measurements, no grid kept.
void plan_frame(const StrategyConfig& cfg, const aie::v1::FrameAssessment& a, aie::v1::EnhancementPlan& plan,
                Levels* levels = nullptr);

// Exponential smoothing of the brightness and UISM over the frames' time:
// each frame moves the level by 1 - exp(-dt / time_constant) of its
// distance to the frame's measurement, so sensor noise and the scene's
// texture no longer make consecutive frames of the same water get different
// parameters, while a step in the water is 90 % followed after 2.3 time
// constants. A new run, or a timestamp that does not advance, starts afresh
// from the frame's measurement; time_constant 0 is no smoothing.
class LevelSmoother {
 public:
  explicit LevelSmoother(double time_constant_s) : tau_(time_constant_s) {}
  // The levels of this frame; plan_frame's grid is kept in them between frames.
  Levels& update(uint64_t run_id, double timestamp, const aie::v1::ImageMetrics& m);

 private:
  double tau_;
  bool started_ = false;
  uint64_t run_ = 0;
  double t_ = 0;
  Levels level_;
};

}  // namespace aie::fusion
