// Inference speed of AquaVisNet on one core, resize included (issue target:
// <= 3 ms per 640x480 frame). Run: build-*/bin/bench_aquavisnet
#include <benchmark/benchmark.h>

#include <filesystem>

#include <opencv2/core/utility.hpp>
#include <opencv2/dnn.hpp>

#include "aie/aquavisnet/model.hpp"
#include "aie/aquavisnet/onnx_io.hpp"
#include "plugin_abi.hpp"
#include "test_images.hpp"

namespace fs = std::filesystem;
using namespace aie::aquavisnet;

namespace {

const cv::Mat& frame() {
  static const cv::Mat f = aie::test::synthetic_scene(9, {640, 480});
  return f;
}

const std::string& model_path() {
  static const std::string p = [] {
    const fs::path path = fs::temp_directory_path() / "aie_bench_aquavisnet.onnx";
    write_onnx(random_weights(1), path.string());  // speed does not depend on the values
    return path.string();
  }();
  return p;
}

void BM_Preprocess(benchmark::State& state) {
  cv::setNumThreads(1);
  cv::Mat blob;
  for (auto _ : state) {
    preprocess(frame(), blob);
    benchmark::DoNotOptimize(blob.data);
  }
}
BENCHMARK(BM_Preprocess)->Unit(benchmark::kMillisecond);

// The baseline for BM_Preprocess's resize: OpenCV 4.6's own INTER_AREA, which
// for 640x480 -> 128x128 (scale 5 x 3.75) takes its generic area path.
void BM_ResizeOpenCvInterArea(benchmark::State& state) {
  cv::setNumThreads(1);
  cv::Mat small;
  for (auto _ : state) {
    cv::resize(frame(), small, cv::Size(kInputSize, kInputSize), 0, 0, cv::INTER_AREA);
    benchmark::DoNotOptimize(small.data);
  }
}
BENCHMARK(BM_ResizeOpenCvInterArea)->Unit(benchmark::kMillisecond);

// The preprocessing's resize (area_resize_bgr8, bit-identical for this size).
void BM_ResizeOwnArea(benchmark::State& state) {
  cv::Mat small;
  for (auto _ : state) {
    area_resize_bgr8(frame(), small, kInputSize, kInputSize);
    benchmark::DoNotOptimize(small.data);
  }
}
BENCHMARK(BM_ResizeOwnArea)->Unit(benchmark::kMillisecond);

// Where OpenCV DNN spends a forward pass (1 thread): per-layer mean
// milliseconds from Net::getPerfProfile, as counters.
void BM_OpenCvForwardLayers(benchmark::State& state) {
  cv::setNumThreads(1);
  cv::dnn::Net net = cv::dnn::readNetFromONNX(model_path());
  cv::Mat blob;
  preprocess(frame(), blob);
  const std::vector<cv::String> names = net.getLayerNames();
  std::vector<double> sum(names.size(), 0.0);
  int64_t runs = 0;
  for (auto _ : state) {
    net.setInput(blob);
    cv::Mat out = net.forward();
    benchmark::DoNotOptimize(out.data);
    std::vector<double> t;
    net.getPerfProfile(t);
    for (size_t k = 0; k < t.size() && k < sum.size(); ++k) sum[k] += t[k];
    ++runs;
  }
  const double to_ms = 1000.0 / cv::getTickFrequency() / static_cast<double>(std::max<int64_t>(runs, 1));
  for (size_t k = 0; k < names.size(); ++k) {
    std::string n = names[k];
    const auto bang = n.rfind('!');
    if (bang != std::string::npos) n = n.substr(bang + 1);
    if (sum[k] * to_ms >= 0.005) state.counters[n + "_ms"] = sum[k] * to_ms;
  }
}
BENCHMARK(BM_OpenCvForwardLayers)->Unit(benchmark::kMillisecond);

// Resize + OpenCV DNN forward, `threads` OpenCV threads.
void BM_OpenCvForward(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(0)));
  cv::dnn::Net net = cv::dnn::readNetFromONNX(model_path());
  cv::Mat blob;
  for (auto _ : state) {
    preprocess(frame(), blob);
    net.setInput(blob);
    cv::Mat out = net.forward();
    benchmark::DoNotOptimize(out.data);
  }
  cv::setNumThreads(1);
}
BENCHMARK(BM_OpenCvForward)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond);

// The same at 1 thread with cv::resize(INTER_AREA) in place of the
// preprocessing's own area resize (identical output for 640x480): the
// baseline that shows what the own resize saves per network run.
void BM_OpenCvForwardCvResize(benchmark::State& state) {
  cv::setNumThreads(1);
  cv::dnn::Net net = cv::dnn::readNetFromONNX(model_path());
  cv::Mat small, blob;
  const int shape[] = {1, kInputChannels, kInputSize, kInputSize};
  for (auto _ : state) {
    cv::resize(frame(), small, cv::Size(kInputSize, kInputSize), 0, 0, cv::INTER_AREA);
    blob.create(4, shape, CV_32F);
    to_input_chw(small, blob.ptr<float>());
    net.setInput(blob);
    cv::Mat out = net.forward();
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_OpenCvForwardCvResize)->Unit(benchmark::kMillisecond);

// Through the plugin ABI, every_n = N: the mean cost per frame.
void BM_PluginClassify(benchmark::State& state) {
  cv::setNumThreads(1);
  aie::test::AbiInstance inst(
      aie::test::built_plugin("aquavisnet"),
      aie::test::params_with({aie::test::text("model", model_path()), aie::test::integer("every_n", state.range(0))}));
  if (!inst.ok()) {
    state.SkipWithError(inst.created().error.c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(inst.classify(frame()));
}
BENCHMARK(BM_PluginClassify)->Arg(1)->Arg(2)->Arg(3)->ArgName("every_n")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
