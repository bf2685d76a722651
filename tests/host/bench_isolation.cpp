// bench_isolation [FRAMES]: the isolated chain's overhead per 640x480 frame
// against the in-process chain, in the same process, for an empty plan (the
// round trip alone) and one enhancer (test_invert, whose output comes back
// through the shared region); prints median and mean ms, the overhead, the
// ratio, and peak RSS of the host and of the child.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "aie/host/enhancement_chain.hpp"
#include "aie/isolation/isolated_chain.hpp"
#include "test_helpers.hpp"

namespace {

struct Stats {
  double median = 0, mean = 0;
};

Stats stats(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size())};
}

template <class Chain>
std::vector<double> time_chain(Chain& chain, const std::vector<cv::Mat>& frames, int n) {
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = chain.process(frames[static_cast<size_t>(i) % frames.size()], static_cast<uint64_t>(i), i / 30.0);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (r.failed) {
      std::fprintf(stderr, "frame %d failed: %s\n", i, r.error.c_str());
      std::exit(1);
    }
  }
  return ms;
}

double rss_mb(int who) {
  rusage u{};
  getrusage(who, &u);
  return u.ru_maxrss / 1024.0;
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 500;
  aie::test::TempDir t;
  std::vector<cv::Mat> frames(8);
  for (auto& f : frames) {
    f.create(480, 640, CV_8UC3);
    cv::randu(f, cv::Scalar::all(0), cv::Scalar::all(256));
  }
  const auto reg = aie::host::PluginRegistry::discover({{AIE_FIXTURE_DIR}, false, false});
  const std::string plans[][2] = {
      {"empty plan", ""},
      {"test_invert", "enhancers { plugin: \"test_invert\" }\nfixed_plan { stages { step { plugin: \"test_invert\" } } }\n"}};
  std::printf("%d frames of 640x480 per chain (first 20 of each not timed)\n", n);
  std::printf("%-12s %12s %12s %12s %12s %10s %8s\n", "chain", "in-proc med", "isolated med", "in-proc mean",
              "isol. mean", "overhead", "ratio");
  for (const auto& [label, body] : plans) {
    const std::string mission = t.write("m.pbtxt", "name: \"bench\"\nplugin_dirs: \"" + std::string(AIE_FIXTURE_DIR) +
                                                       "\"\n" + body);
    aie::host::EnhancementChain local(aie::host::load_mission(mission), reg);
    aie::isolation::IsolatedChain::Options o;
    o.mission = mission;
    aie::isolation::IsolatedChain isolated(o);
    time_chain(local, frames, 20);
    time_chain(isolated, frames, 20);
    const Stats a = stats(time_chain(local, frames, n));
    const Stats b = stats(time_chain(isolated, frames, n));
    std::printf("%-12s %9.3f ms %9.3f ms %9.3f ms %9.3f ms %7.3f ms %7.2fx\n", label.c_str(), a.median, b.median,
                a.mean, b.mean, b.median - a.median, b.median / a.median);
  }
  std::printf("peak RSS: host %.1f MiB, largest child %.1f MiB\n", rss_mb(RUSAGE_SELF), rss_mb(RUSAGE_CHILDREN));
  return 0;
}
