// The `fusion` plugin: the paper's serial-parallel fusion strategy behind the ABI.
#include "aie/sdk/plugin.hpp"
#include "fusion_strategy.hpp"

namespace {

using aie::sdk::number_param;

class FusionPlugin : public aie::sdk::Fusion {
 public:
  // The levels the parameters derive from are smoothed over the run's frames.
  static constexpr uint32_t flags() { return AIE_FLAG_STATEFUL_IN_ORDER; }
  static std::vector<aie::v1::ParamSpec> param_specs() {
    const aie::fusion::StrategyConfig d;
    return {
        aie::sdk::text_param("lowlight_enhancer", d.lowlight_enhancer, {}, "enhancer for low light (SUB-CLAHE parameters)"),
        aie::sdk::text_param("turbid_enhancer", d.turbid_enhancer, {}, "enhancer for turbidity (DCP-UTI parameters)"),
        number_param("brightness_dark", d.brightness_dark, 0.0, 4.0, "brightness at or under which low-light parameters are strongest"),
        number_param("brightness_bright", d.brightness_bright, 0.0, 4.0, "brightness at or over which low-light parameters are mildest"),
        number_param("beta_min", d.beta_min, 0.0, 1.0, "SUB-CLAHE clip factor for the brightest low-light frames"),
        number_param("beta_max", d.beta_max, 0.0, 1.0, "SUB-CLAHE clip factor for the darkest frames"),
        aie::sdk::integer_param("grid_min", d.grid_min, 8, 16, "SUB-CLAHE tiles per side for the brightest low-light frames"),
        aie::sdk::integer_param("grid_max", d.grid_max, 8, 16, "SUB-CLAHE tiles per side for the darkest frames"),
        number_param("denoise_min", d.denoise_min, 0.0, 3.0, "SUB-CLAHE pre-smoothing (px) for the brightest low-light frames"),
        number_param("denoise_max", d.denoise_max, 0.0, 3.0, "SUB-CLAHE pre-smoothing (px) for the darkest frames"),
        number_param("uism_turbid", d.uism_turbid, 0.0, 20.0, "UISM at or under which de-turbidity is strongest"),
        number_param("uism_clear", d.uism_clear, 0.0, 20.0, "UISM at or over which de-turbidity is mildest"),
        number_param("omega_min", d.omega_min, 0.5, 1.0, "DCP-UTI omega for the clearest turbid frames"),
        number_param("omega_max", d.omega_max, 0.5, 1.0, "DCP-UTI omega for the most turbid frames"),
        number_param("clarity_min", d.clarity_min, 0.0, 3.0, "DCP-UTI clarity for the clearest turbid frames"),
        number_param("clarity_max", d.clarity_max, 0.0, 3.0, "DCP-UTI clarity for the most turbid frames"),
        number_param("dehaze_denoise_min", d.dehaze_denoise_min, 0.0, 3.0, "DCP-UTI pre-smoothing (px) for the clearest turbid frames"),
        number_param("dehaze_denoise_max", d.dehaze_denoise_max, 0.0, 3.0, "DCP-UTI pre-smoothing (px) for the most turbid frames"),
        aie::sdk::flag_param("equalise_after_dehaze", d.equalise_after_dehaze,
                             "turbid frames: SUB-CLAHE after DCP-UTI (false: DCP-UTI alone, the paper's plan)"),
        number_param("after_dehaze_beta", d.after_dehaze_beta, 0.0, 1.0, "SUB-CLAHE clip factor after DCP-UTI on turbid frames"),
        number_param("after_dehaze_denoise", d.after_dehaze_denoise, 0.0, 3.0, "SUB-CLAHE pre-smoothing (px) after DCP-UTI on turbid frames"),
        aie::sdk::text_param("combined", d.combined, {"serial", "parallel"},
                             "lowlight_turbid frames: serial (dehaze, then equalise) or parallel (fused)"),
        number_param("min_confidence", d.min_confidence, 0.0, 1.0,
                     "classifier probability of darkness / turbidity under which it is not treated (0: off)"),
        number_param("dark_max_brightness", d.dark_max_brightness, 0.0, 4.0,
                     "brightness at or over which a frame is not treated as dark, whatever its label (4: off)"),
        number_param("turbid_max_contrast", d.turbid_max_contrast, 0.0, 1.0,
                     "RMS contrast at or over which a frame that is not dark is not dehazed, whatever its label (1: off)"),
        number_param("dark_min_noise", d.dark_min_noise, 0.0, 20.0,
                     "luma noise (Immerkaer, grey levels) under which a dark frame is not equalised; its dehazing stays (0: off)"),
        number_param("dark_turbid_max_block_contrast", d.dark_turbid_max_block_contrast, 0.0, 1.0,
                     "median 32x32 block contrast over which a dark frame is not dehazed, whatever its label; its darkness treatment stays (1: off)"),
        number_param("smoothing_time", kSmoothingTime, 0.0, 5.0,
                     "time constant of the brightness and UISM the parameters derive from (0: each frame's own)", "s"),
    };
  }

  explicit FusionPlugin(const aie::sdk::Params& p) : smoother_(p.number("smoothing_time")) {
    cfg_.lowlight_enhancer = p.text("lowlight_enhancer");
    cfg_.turbid_enhancer = p.text("turbid_enhancer");
    cfg_.brightness_dark = p.number("brightness_dark");
    cfg_.brightness_bright = p.number("brightness_bright");
    cfg_.beta_min = p.number("beta_min");
    cfg_.beta_max = p.number("beta_max");
    cfg_.grid_min = static_cast<int>(p.integer("grid_min"));
    cfg_.grid_max = static_cast<int>(p.integer("grid_max"));
    cfg_.denoise_min = p.number("denoise_min");
    cfg_.denoise_max = p.number("denoise_max");
    cfg_.uism_turbid = p.number("uism_turbid");
    cfg_.uism_clear = p.number("uism_clear");
    cfg_.omega_min = p.number("omega_min");
    cfg_.omega_max = p.number("omega_max");
    cfg_.clarity_min = p.number("clarity_min");
    cfg_.clarity_max = p.number("clarity_max");
    cfg_.dehaze_denoise_min = p.number("dehaze_denoise_min");
    cfg_.dehaze_denoise_max = p.number("dehaze_denoise_max");
    cfg_.equalise_after_dehaze = p.flag("equalise_after_dehaze");
    cfg_.after_dehaze_beta = p.number("after_dehaze_beta");
    cfg_.after_dehaze_denoise = p.number("after_dehaze_denoise");
    cfg_.combined = p.text("combined");
    cfg_.min_confidence = p.number("min_confidence");
    cfg_.dark_max_brightness = p.number("dark_max_brightness");
    cfg_.turbid_max_contrast = p.number("turbid_max_contrast");
    cfg_.dark_min_noise = p.number("dark_min_noise");
    cfg_.dark_turbid_max_block_contrast = p.number("dark_turbid_max_block_contrast");
    if (cfg_.brightness_bright <= cfg_.brightness_dark)
      throw aie::sdk::ParamError(aie::sdk::ParamError::Kind::Range, "fusion: brightness_bright must exceed brightness_dark", "brightness_bright");
    if (cfg_.uism_clear <= cfg_.uism_turbid)
      throw aie::sdk::ParamError(aie::sdk::ParamError::Kind::Range, "fusion: uism_clear must exceed uism_turbid", "uism_clear");
  }

  // Without the frame's time and run (a host that passes none), each frame
  // is planned on its own measurements.
  void plan_frame(const aie::sdk::Frame& frame, const aie::v1::FrameAssessment& a,
                  aie::v1::EnhancementPlan& plan) override {
    if (!frame.known) {
      aie::fusion::plan_frame(cfg_, a, plan);
      return;
    }
    aie::fusion::plan_frame(cfg_, a, plan, &smoother_.update(frame.run_id, frame.timestamp, a.metrics()));
  }

 private:
  // 90 % of a step in the water is followed after 0.7 s (docs/experiments/
  // 2026-12-22-fusion-temporal-smoothing.md).
  static constexpr double kSmoothingTime = 0.3;
  aie::fusion::StrategyConfig cfg_;
  aie::fusion::LevelSmoother smoother_;
};

}  // namespace

AIE_FUSION_PLUGIN(FusionPlugin, "fusion", "1.1.0",
                  "serial-parallel fusion strategy: label + brightness + UISM -> SUB-CLAHE / DCP-UTI plan")
