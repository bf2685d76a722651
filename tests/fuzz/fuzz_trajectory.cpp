// libFuzzer target: any bytes as the trajectory file of `aie eval` (TUM,
// KITTI or EuRoC csv, as read_trajectory tells them apart) read or throw
// std::runtime_error; what is read is finite, in time order, with unit
// quaternions, and evaluates against itself or throws invalid_argument.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#include "aie/eval/evaluate.hpp"
#include "aie/eval/trajectory.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  for (const char* name : {"trajectory.txt", "trajectory.csv"}) {
    const auto path = aie::fuzz::scratch() / name;
    aie::fuzz::write_input(path, data, size);
    aie::eval::Trajectory t;
    try {
      t = aie::eval::read_trajectory(path.string());
    } catch (const std::runtime_error&) {
      continue;
    }
    for (size_t i = 0; i < t.size(); ++i) {
      const auto& p = t.poses[i];
      if (!std::isfinite(p.timestamp) || !p.t.allFinite() || std::abs(p.q.norm() - 1.0) > 1e-6) std::abort();
      if (i > 0 && p.timestamp < t.poses[i - 1].timestamp) std::abort();
    }
    try {
      (void)aie::eval::evaluate(t, t, {});
    } catch (const std::invalid_argument&) {
    }
  }
  return 0;
}
