// libFuzzer target: any text given to the mission parser parses or throws
// MissionError naming the file, nothing else (no crash, no other exception).
// scripts/fuzz builds and runs it; the corpus starts from config/missions.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "aie/host/mission.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const aie::host::Mission m = aie::host::parse_mission(text, "fuzz.pbtxt");
    // What parsed must locate its fields without failing.
    (void)m.where("slam");
    (void)m.where("enhancers[0].params[0]");
  } catch (const aie::host::MissionError& e) {
    if (std::string(e.what()).rfind("fuzz.pbtxt", 0) != 0) std::abort();  // the error names the file first
  }
  return 0;
}
