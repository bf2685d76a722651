// Speed of the enhancers and metrics on one 640x480 BGR frame, one thread.
// After the usual table it prints SUB-CLAHE's time as a ratio of OpenCV's
// CLAHE run per channel in the same process.
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/metrics/metrics.hpp"
#include "dcp_uti.hpp"
#include "sub_clahe.hpp"

namespace {

// A deterministic textured, dim, blue-green frame.
const cv::Mat& frame() {
  static const cv::Mat img = [] {
    cv::Mat m(480, 640, CV_8UC3);
    cv::RNG rng(42);
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x) {
        const double s = 0.5 + 0.3 * std::sin(x * 0.05) * std::cos(y * 0.04) + 0.15 * std::sin((x + y) * 0.011);
        m.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(150 * s + 40 + rng.gaussian(6)),
                                          cv::saturate_cast<uint8_t>(130 * s + 30 + rng.gaussian(6)),
                                          cv::saturate_cast<uint8_t>(40 * s + rng.gaussian(4)));
      }
    return m;
  }();
  return img;
}

void BM_SubClahe(benchmark::State& state) {
  aie::clahe_sub::SubClaheSettings s;
  s.grid_cols = s.grid_rows = static_cast<int>(state.range(0));
  cv::Mat out;
  for (auto _ : state) {
    aie::clahe_sub::sub_clahe(frame(), out, s);
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_SubClahe)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond);

void BM_OpenCvClahePerChannel(benchmark::State& state) {
  const auto clahe = cv::createCLAHE(2.0, cv::Size(8, 8));
  cv::Mat planes[3], out;
  for (auto _ : state) {
    cv::split(frame(), planes);
    for (auto& p : planes) clahe->apply(p, p);
    cv::merge(planes, 3, out);
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_OpenCvClahePerChannel)->Unit(benchmark::kMillisecond);

void BM_DcpUti(benchmark::State& state) {
  aie::dcp_uti::DcpSettings s;
  cv::Mat out;
  for (auto _ : state) {
    aie::dcp_uti::dcp_uti(frame(), out, s);
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_DcpUti)->Unit(benchmark::kMillisecond);

void BM_DcpPlain(benchmark::State& state) {  // He et al.: no chromatic check, no clarity
  aie::dcp_uti::DcpSettings s;
  s.chromatic_check = false;
  s.clarity = 0.0;
  cv::Mat out;
  for (auto _ : state) {
    aie::dcp_uti::dcp_uti(frame(), out, s);
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_DcpPlain)->Unit(benchmark::kMillisecond);

void BM_MetricsMeasure(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(aie::metrics::measure(frame()));
}
BENCHMARK(BM_MetricsMeasure)->Unit(benchmark::kMillisecond);

void BM_Uiqm(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(aie::metrics::uiqm(frame()));
}
BENCHMARK(BM_Uiqm)->Unit(benchmark::kMillisecond);

// What the host measures per classified frame for the fusion plugin: brightness
// and UISM (as before), and the RMS contrast its checks added.
void BM_AssessmentUismAndBrightness(benchmark::State& state) {
  for (auto _ : state) {
    benchmark::DoNotOptimize(aie::metrics::average_brightness(frame()));
    benchmark::DoNotOptimize(aie::metrics::uism(frame()));
  }
}
BENCHMARK(BM_AssessmentUismAndBrightness)->Unit(benchmark::kMillisecond);

void BM_RmsContrast(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(aie::metrics::rms_contrast(frame()));
}
BENCHMARK(BM_RmsContrast)->Unit(benchmark::kMillisecond);

// The luma's noise (Immerkaer), the fusion's dark_min_noise check: about 1 ms a frame wanted.
void BM_NoiseSigma(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(aie::metrics::noise_sigma(frame()));
}
BENCHMARK(BM_NoiseSigma)->Unit(benchmark::kMillisecond);

// The median 32x32 block contrast, the fusion's dark_turbid_max_block_contrast check: about 1 ms a frame wanted.
void BM_BlockContrast(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(aie::metrics::block_contrast(frame()));
}
BENCHMARK(BM_BlockContrast)->Unit(benchmark::kMillisecond);

void BM_Uciqe(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(aie::metrics::uciqe(frame()));
}
BENCHMARK(BM_Uciqe)->Unit(benchmark::kMillisecond);

// Keeps each benchmark's CPU time per iteration for the ratio line (on a
// shared machine the wall time also counts waiting for a core).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs)
      if (r.run_type == Run::RT_Iteration) ms_[r.benchmark_name()] = r.GetAdjustedCPUTime();
  }
  double ms(const std::string& name) const {
    const auto it = ms_.find(name);
    return it == ms_.end() ? std::nan("") : it->second;
  }

 private:
  std::map<std::string, double> ms_;
};

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // the targets are for one core
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double ours = reporter.ms("BM_SubClahe/8"), opencv = reporter.ms("BM_OpenCvClahePerChannel");
  const double dcp = reporter.ms("BM_DcpUti");
  if (std::isfinite(dcp) && std::isfinite(opencv) && opencv > 0)
    std::printf("DCP-UTI / OpenCV CLAHE per channel (CPU time): %.2f (%.3f ms)\n", dcp / opencv, dcp);
  if (std::isfinite(ours) && std::isfinite(opencv) && opencv > 0)
    std::printf("SUB-CLAHE 8x8 / OpenCV CLAHE per channel (CPU time): %.2f (%.3f ms vs %.3f ms)\n", ours / opencv, ours,
                opencv);
  benchmark::Shutdown();
  return 0;
}
