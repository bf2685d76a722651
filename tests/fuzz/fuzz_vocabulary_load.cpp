// libFuzzer target: any bytes given to Vocabulary::deserialize load or throw
// VocabularyError, nothing else. Each input is tried as it is and with its
// trailing hash rewritten to match, so that the fuzzer gets past the hash to
// the structural checks. scripts/fuzz builds and runs it (seeds:
// tests/fixtures/vocabulary/); fuzz.replay.fuzz_vocabulary_load replays the
// seeds and regressions in every build.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "aie/place/vocabulary.hpp"
#include "place_testing.hpp"

namespace {

void try_load(const std::vector<uint8_t>& bytes) {
  try {
    const aie::place::Vocabulary v = aie::place::Vocabulary::deserialize(bytes, "fuzz input");
    // What loaded must work: a descent from the root and the same bytes back.
    const uint8_t query[aie::place::kDescriptorBytes] = {};
    if (v.transform(query) >= v.word_count()) std::abort();
    if (v.serialize() != bytes) std::abort();
  } catch (const aie::place::VocabularyError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  try_load(bytes);
  if (bytes.size() >= 8) {
    aie::place::test::reseal(bytes);
    try_load(bytes);
  }
  return 0;
}
