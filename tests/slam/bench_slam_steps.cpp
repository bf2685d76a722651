// Google Benchmark of the per-frame steps: ORB extraction, pose-only
// optimisation and a local BA of the size seen on the simulated pool.
#include <benchmark/benchmark.h>

#include "aie/slam/feature/orb_extractor.hpp"
#include "aie/slam/optimize/bundle_adjustment.hpp"
#include "map_fixture.hpp"

namespace {

using namespace aie::slam;

void BM_OrbExtract(benchmark::State& state) {
  test::SyntheticRoom room(8, 8, 3, 7);
  const cv::Mat image = room.render(test::test_camera(), test::circle_trajectory(1, 20, 1.0, 20.0)[0].T_world_cam);
  OrbParams params;
  params.features = static_cast<int>(state.range(0));
  OrbExtractor extractor(params);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  for (auto _ : state) {
    extractor.extract(image, kps, desc);
    benchmark::DoNotOptimize(desc.data);
  }
}
BENCHMARK(BM_OrbExtract)->Arg(1000)->Arg(2000)->Unit(benchmark::kMillisecond);

void BM_PoseOptimization(benchmark::State& state) {
  test::MapFixture fx;
  fx.make_points(static_cast<int>(state.range(0)));
  const Eigen::Isometry3d truth = test::row_pose(2);
  Frame frame = fx.make_frame(1, truth, 0.5);
  for (size_t i = 0; i < fx.world_points.size(); ++i)
    frame.map_points[i] = std::make_shared<MapPoint>(i, 0, fx.world_points[i], nullptr);
  for (auto _ : state) {
    frame.T_cw = test::perturbed(truth, 0.02, 1.0, fx.rng);
    benchmark::DoNotOptimize(optimize_pose(frame));
  }
}
BENCHMARK(BM_PoseOptimization)->Arg(300)->Arg(600)->Unit(benchmark::kMillisecond);

void BM_LocalBundleAdjustment(benchmark::State& state) {
  // 13 keyframes in the window, 3 fixed, every point seen by all (~ 16 x points observations).
  test::MapFixture fx;
  fx.make_points(static_cast<int>(state.range(0)));
  Map map(0);
  std::vector<std::shared_ptr<KeyFrame>> kfs;
  for (int k = 0; k < 16; ++k) {
    kfs.push_back(std::make_shared<KeyFrame>(k, 0, fx.make_frame(k, test::row_pose(k), 0.5)));
    map.add_keyframe(kfs.back());
  }
  for (size_t i = 0; i < fx.world_points.size(); ++i) {
    auto mp = std::make_shared<MapPoint>(i, 0, fx.world_points[i], kfs[0].get());
    for (auto& kf : kfs) {
      kf->map_points[i] = mp;
      mp->add_observation(kf.get(), static_cast<int>(i));
    }
    map.add_point(mp);
  }
  for (auto& kf : kfs) kf->update_connections();
  uint64_t mark = 1;
  for (auto _ : state) {
    BundleAdjuster ba;
    ba.collect_local(map, *kfs[15], mark++);
    ba.solve(5, 5);
    benchmark::DoNotOptimize(ba.observation_count());
  }
}
BENCHMARK(BM_LocalBundleAdjustment)->Arg(300)->Arg(600)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
