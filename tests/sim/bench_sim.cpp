// Rendering speed of the simulator at 640x480 (frames/s = items_per_second).
#include <benchmark/benchmark.h>

#include "aie/sim/renderer.hpp"
#include "aie/sim/trajectory.hpp"

namespace {

const aie::sim::Scene& scene() {
  static const aie::sim::Scene s(aie::sim::SceneOptions{}, 1);
  return s;
}

void render_condition(benchmark::State& state, const char* condition) {
  const auto cam = aie::camera::paper_camera(false);
  const aie::sim::Renderer renderer(scene(), cam);
  aie::sim::TrajectoryOptions t;
  t.frames = 400;
  const auto poses = aie::sim::make_trajectory(t, scene().options(), 1);
  const aie::sim::WaterParams water = aie::sim::preset(condition).to_params();
  aie::sim::RenderOutput out;
  size_t i = 0;
  for (auto _ : state) {
    renderer.render(poses[i % poses.size()].T_wc, water, i, out);
    benchmark::DoNotOptimize(out.image.data);
    i += 7;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

void BM_RenderGeometry(benchmark::State& state) {
  const auto cam = aie::camera::paper_camera(false);
  const aie::sim::Renderer renderer(scene(), cam);
  aie::sim::TrajectoryOptions t;
  t.frames = 400;
  const auto poses = aie::sim::make_trajectory(t, scene().options(), 1);
  aie::sim::RenderOutput out;
  size_t i = 0;
  for (auto _ : state) {
    renderer.render_geometry(poses[i % poses.size()].T_wc, out);
    i += 7;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

}  // namespace

BENCHMARK_CAPTURE(render_condition, normal, "normal")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_condition, lowlight_B, "lowlight_B")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_condition, turbid_B, "turbid_B")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderGeometry)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
