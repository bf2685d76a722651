// Speed of the shipped vocabulary: loading it, the words of a 1000-feature
// frame (with and without the direct index) and one score, one thread; and a
// relocalisation query of the SLAM's keyframe database over 500 keyframes.
#include <algorithm>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include "aie/place/vocabulary.hpp"
#include "aie/slam/data/keyframe_database.hpp"
#include "aie/slam/data/map.hpp"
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

// 500 keyframes along a strip of texture, 4 px apart (a slow pass over one
// place: a frame shares words with the ~150 keyframes that overlap it, the
// hard case for the query), each covisible with its 20 nearest; the query is
// a view between two of them.
struct StripDatabase {
  static constexpr int kKeyframes = 500;
  static constexpr int kStep = 4;
  std::shared_ptr<aie::slam::Map> map = std::make_shared<aie::slam::Map>(0);
  aie::slam::KeyFrameDatabase db{vocabulary().word_count()};
  std::vector<std::shared_ptr<aie::slam::KeyFrame>> keyframes;
  aie::place::BowVector query;

  StripDatabase() {
    cv::Mat strip(480, 640 + kKeyframes * kStep, CV_8U);
    cv::RNG rng(7);
    rng.fill(strip, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(strip, strip, cv::Size(7, 7), 2.0);
    const aie::slam::OrbExtractor extractor(aie::slam::OrbParams{});
    aie::camera::PinholeCamera cam;
    cam.width = 640;
    cam.height = 480;
    cam.fx = cam.fy = 450;
    cam.cx = 319.5;
    cam.cy = 239.5;
    auto camera = std::make_shared<const aie::slam::CameraGeometry>(cam);
    auto pyramid = std::make_shared<const aie::slam::ScalePyramid>(8, 1.2);
    auto features_at = [&](int x) {
      auto f = std::make_shared<aie::slam::Features>();
      extractor.extract(strip(cv::Rect(x, 0, 640, 480)).clone(), f->keypoints, f->descriptors);
      return f;
    };
    std::vector<std::shared_ptr<const aie::slam::Features>> features;
    for (int k = 0; k < kKeyframes; ++k) {
      features.push_back(features_at(k * kStep));
      aie::slam::Frame frame;
      frame.id = static_cast<uint64_t>(k);
      frame.camera = camera;
      frame.pyramid = pyramid;
      frame.features = features.back();
      frame.map_points.assign(frame.features->size(), nullptr);
      frame.outlier.assign(frame.features->size(), false);
      keyframes.push_back(std::make_shared<aie::slam::KeyFrame>(k, 0, frame));
      aie::slam::MapLock lock(map->mutex);
      map->add_keyframe(keyframes.back());
    }
    {
      aie::slam::MapLock lock(map->mutex);
      for (int k = 0; k < kKeyframes; ++k)
        for (int j = std::max(0, k - 10); j <= std::min(kKeyframes - 1, k + 10); ++j)
          if (j != k) keyframes[k]->covisibility[j] = {keyframes[j].get(), 100 - 5 * std::abs(j - k)};
    }
    for (int k = 0; k < kKeyframes; ++k)
      db.add(map, keyframes[k], aie::slam::compute_words(vocabulary(), features[k]->descriptors));
    query = aie::slam::compute_words(vocabulary(), features_at(kKeyframes / 2 * kStep + kStep / 2)->descriptors)->bow;
  }
};

void BM_RelocalisationQuery500Keyframes(benchmark::State& state) {
  static const StripDatabase strip;
  size_t candidates = 0;
  for (auto _ : state) {
    const auto c = strip.db.relocalisation_candidates(strip.query);
    candidates = c.size();
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["keyframes"] = static_cast<double>(strip.db.size());
  state.counters["candidates"] = static_cast<double>(candidates);
}
BENCHMARK(BM_RelocalisationQuery500Keyframes)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
