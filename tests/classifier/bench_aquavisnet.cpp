// Inference speed of AquaVisNet on one core, resize included (issue target:
// <= 3 ms per 640x480 frame). Run: build-*/bin/bench_aquavisnet
#include <benchmark/benchmark.h>

#include <filesystem>

#include <opencv2/core/utility.hpp>
#include <opencv2/dnn.hpp>

#include "aie/aquavisnet/model.hpp"
#include "aie/aquavisnet/onnx_io.hpp"
#include "plugin_loader.hpp"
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

// Through the plugin ABI, every_n = N: the mean cost per frame.
void BM_PluginClassify(benchmark::State& state) {
  cv::setNumThreads(1);
  aie::test::AquaVisNetInstance inst(aie::test::params_with(
      {aie::test::text("model", model_path()), aie::test::integer("every_n", state.range(0))}));
  if (!inst.ok()) {
    state.SkipWithError(inst.created().error.c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(inst.classify(frame()));
}
BENCHMARK(BM_PluginClassify)->Arg(1)->Arg(2)->Arg(3)->ArgName("every_n")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
