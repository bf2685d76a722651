// libFuzzer target: any bytes as a TUM rgb.txt and as a EuRoC data.csv open
// as a sequence or throw std::runtime_error; the frames they list (absent)
// are reported and skipped, never a crash.
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "aie/dataset/sequence.hpp"
#include "fuzz_common.hpp"

namespace {

void read_all(const boost::filesystem::path& dir) {
  aie::dataset::OpenOptions o;
  o.on_issue = [](const aie::dataset::FrameIssue&) {};
  try {
    auto sequence = aie::dataset::open_sequence(dir.string(), o);
    aie::dataset::Frame frame;
    while (sequence->next(frame)) {
    }
  } catch (const std::runtime_error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto tum = aie::fuzz::scratch() / "tum";
  aie::fuzz::write_input(tum / "rgb.txt", data, size);
  read_all(tum);
  const auto euroc = aie::fuzz::scratch() / "euroc";
  aie::fuzz::write_input(euroc / "mav0" / "cam0" / "data.csv", data, size);
  read_all(euroc);
  return 0;
}
