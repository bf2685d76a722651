// Speed of the shipped vocabulary: loading it, the words of a 1000-feature
// frame (with and without the direct index) and one score, one thread.
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include "aie/place/vocabulary.hpp"
#include "aie/slam/feature/orb_extractor.hpp"

namespace {

const aie::place::Vocabulary& vocabulary() {
  static const aie::place::Vocabulary v = aie::place::Vocabulary::load(AIE_SHIPPED_VOCABULARY);
  return v;
}

// 1000 ORB descriptors of a deterministic textured frame, as the SLAM extracts them.
cv::Mat frame_descriptors(int seed) {
  cv::Mat gray(480, 640, CV_8U);
  cv::RNG rng(seed);
  rng.fill(gray, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(gray, gray, cv::Size(7, 7), 2.0);
  const aie::slam::OrbExtractor extractor(aie::slam::OrbParams{});
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  extractor.extract(gray, keypoints, descriptors);
  return descriptors;
}

void BM_Load(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(aie::place::Vocabulary::load(AIE_SHIPPED_VOCABULARY).hash());
}
BENCHMARK(BM_Load)->Unit(benchmark::kMillisecond);

void BM_TransformFrame(benchmark::State& state) {
  const cv::Mat d = frame_descriptors(1);
  for (auto _ : state) benchmark::DoNotOptimize(vocabulary().transform(d));
  state.counters["descriptors"] = d.rows;
}
BENCHMARK(BM_TransformFrame)->Unit(benchmark::kMicrosecond);

// With the direct index 3 levels up (depth 2 of 5, ORB-SLAM's depth).
void BM_TransformFrameWithFeatureVector(benchmark::State& state) {
  const cv::Mat d = frame_descriptors(1);
  aie::place::BowVector bow;
  aie::place::FeatureVector features;
  for (auto _ : state) {
    vocabulary().transform(d, bow, features, 3);
    benchmark::DoNotOptimize(features.size());
  }
}
BENCHMARK(BM_TransformFrameWithFeatureVector)->Unit(benchmark::kMicrosecond);

void BM_Score(benchmark::State& state) {
  const aie::place::BowVector a = vocabulary().transform(frame_descriptors(1));
  const aie::place::BowVector b = vocabulary().transform(frame_descriptors(2));
  for (auto _ : state) benchmark::DoNotOptimize(aie::place::score(a, b));
  state.counters["words"] = static_cast<double>(a.size());
}
BENCHMARK(BM_Score)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
