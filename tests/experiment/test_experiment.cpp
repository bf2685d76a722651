// host/experiment's table and JSON from run summaries: the figures each
// column shows, and the dashes of a run without them.
#include "aie/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace aie::experiment;

namespace {

Row tracked_row() {
  Row r{"turbid_B", "default", {}};
  auto& s = r.run;
  s.init_time_s = 0.25;
  s.frames_total = 200;
  s.frames_tracked = 180;
  s.frames_posed_after_init = 7;
  s.keyframes = 12;
  s.map_points = 3400;
  s.has_ate = true;
  s.ate.ate.rms = 0.0123;
  s.distance_travelled_m = 2.0;
  s.ate.scale_drift = 1.05;
  s.fps = 31.24;
  s.metrics_json = "{\"frames_total\":200}";
  return r;
}

}  // namespace

TEST(Experiment, ARowShowsEveryFigureOfATrackedRun) {
  EXPECT_EQ(markdown_row(tracked_row()),
            "| turbid_B | default | 0.25 | 90.0% (7) | 12 | 3400 | 12.30 | 0.615% | 1.05 | 31.2 |\n");
}

TEST(Experiment, ARunWithoutFiguresShowsDashes) {
  Row never{"lowlight_C", "baseline", {}};
  never.run.frames_total = 50;
  EXPECT_EQ(markdown_row(never), "| lowlight_C | baseline | never | 0.0% (0) | 0 | 0 | — | — | — | 0.0 |\n");
  Row no_drift = tracked_row();
  no_drift.run.ate.scale_drift = NAN;
  EXPECT_EQ(markdown_row(no_drift),
            "| turbid_B | default | 0.25 | 90.0% (7) | 12 | 3400 | 12.30 | 0.615% | — | 31.2 |\n");
  Row empty{"normal", "baseline", {}};
  EXPECT_EQ(markdown_row(empty), "| normal | baseline | never | 0.0% (0) | 0 | 0 | — | — | — | 0.0 |\n");
}

TEST(Experiment, TheTableHasOneLinePerRunUnderItsHeader) {
  const std::string md = markdown_table({tracked_row(), tracked_row()});
  EXPECT_EQ(md.rfind("| condition | mission | init (s) | tracked (of them posed after init) | keyframes | map points | "
                     "ATE RMS (mm) | ATE / distance | scale drift | fps |\n|---|---|---|---|---|---|---|---|---|---|\n",
                     0),
            0u)
      << md;
  size_t lines = 0;
  for (char c : md) lines += c == '\n';
  EXPECT_EQ(lines, 4u);
}

TEST(Experiment, TheJsonHoldsEachRunsMetricsUnderItsCondition) {
  EXPECT_EQ(to_json({tracked_row()}), "{\"results\":[{\"condition\":\"turbid_B\",\"run\":{\"frames_total\":200}}]}");
  EXPECT_EQ(to_json({}), "{\"results\":[]}");
}
