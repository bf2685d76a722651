// bench_map_file: what a map file costs (slam/io): its size, reading and
// decoding it, a System adopting it (the keyframes' words recomputed and
// indexed), and exporting, encoding and saving it again, each the median of
// --rounds. Not a pass/fail test: CI runs it once on the fuzz seed (label
// bench), the figures in docs/experiments come from real runs' files.
//   bench_map_file FILE [--rounds 5]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "aie/slam/io/map_file.hpp"
#include "aie/slam/system.hpp"

namespace {

using Clock = std::chrono::steady_clock;

// The median wall time of `rounds` calls, in ms.
double median_ms(int rounds, const std::function<void()>& f) {
  std::vector<double> ms;
  for (int i = 0; i < rounds; ++i) {
    const auto t0 = Clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_map_file FILE [--rounds N]\n");
    return 2;
  }
  const std::string path = argv[1];
  int rounds = 5;
  if (argc >= 4 && std::string(argv[2]) == "--rounds") rounds = std::max(1, std::atoi(argv[3]));
  try {
    std::string bytes;
    {
      std::ifstream f(path, std::ios::binary);
      std::ostringstream s;
      s << f.rdbuf();
      bytes = s.str();
    }
    aie::slam::AtlasSnapshot atlas;
    const double read_ms = median_ms(rounds, [&] { atlas = aie::slam::io::read_atlas(path); });
    const double decode_ms = median_ms(rounds, [&] { atlas = aie::slam::io::decode_atlas(bytes, path); });
    size_t keyframes = 0, points = 0, keypoints = 0;
    for (const auto& m : atlas.maps) {
      keyframes += m.keyframes.size();
      points += m.points.size();
      for (const auto& k : m.keyframes) keypoints += k.keypoints.size();
    }
    std::printf("%s: %.2f MB, %zu maps, %zu keyframes (%zu keypoints), %zu points\n", path.c_str(),
                bytes.size() / 1e6, atlas.maps.size(), keyframes, keypoints, points);
    std::printf("read_atlas (read, decode, check) %.1f ms, of which decode and check %.1f ms (median of %d)\n", read_ms,
                decode_ms, rounds);
    aie::slam::Config config;
    config.levels = atlas.features.levels;
    config.scale_factor = atlas.features.scale_factor;
    config.deterministic = true;
    // The system is made outside the timing: its vocabulary loads once per process.
    std::vector<std::unique_ptr<aie::slam::System>> systems;
    for (int i = 0; i < rounds; ++i) systems.push_back(std::make_unique<aie::slam::System>(atlas.camera, config));
    size_t next = 0;
    double adopt_ms = 0;
    try {
      adopt_ms = median_ms(rounds, [&] { systems[next++]->adopt_atlas(atlas); });
    } catch (const aie::slam::AtlasMismatch& e) {
      std::printf("adopt: refused (%s)\n", e.what());
      return 0;
    }
    const aie::slam::System& slam = *systems.front();
    aie::slam::AtlasSnapshot exported;
    const double export_ms = median_ms(rounds, [&] { exported = slam.export_atlas(); });
    std::string encoded;
    const double encode_ms = median_ms(rounds, [&] { encoded = aie::slam::io::encode_atlas(exported); });
    const std::string out = path + ".bench";
    const double save_ms = median_ms(rounds, [&] { aie::slam::io::save_atlas(slam, out); });
    std::remove(out.c_str());
    std::printf("adopt (words recomputed, %d keyframes indexed) %.1f ms\n", slam.stats().keyframes_indexed, adopt_ms);
    std::printf("load = read_atlas + adopt: %.1f ms\n", read_ms + adopt_ms);
    std::printf("export %.1f ms, encode %.1f ms, save (export, encode, write, rename) %.1f ms\n", export_ms, encode_ms,
                save_ms);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_map_file: %s\n", e.what());
    return 1;
  }
}
