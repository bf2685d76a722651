// libFuzzer target: any bytes as a map file (`aie run --load-map`) decode or
// throw MapFileError; what decodes passes validate(). The checksum would
// stop almost every mutation before the Protobuf parser, so each input is
// also tried as the payload of a header with the right checksum.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "aie/slam/io/map_file.hpp"

namespace {

uint64_t fnv1a64(const std::string& s) {
  uint64_t h = 14695981039346656037ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

void put_le(std::string& out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

void decode(const std::string& bytes) {
  try {
    const aie::slam::AtlasSnapshot atlas = aie::slam::io::decode_atlas(bytes, "fuzz.aiemap");
    if (!aie::slam::validate(atlas).empty()) std::abort();
    // What decodes encodes again to a file that decodes.
    (void)aie::slam::io::decode_atlas(aie::slam::io::encode_atlas(atlas), "again.aiemap");
  } catch (const aie::slam::io::MapFileError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  decode(input);
  const bool framed = size >= aie::slam::io::kMapHeaderBytes &&
                      std::memcmp(data, aie::slam::io::kMapFileMagic, sizeof aie::slam::io::kMapFileMagic) == 0;
  const std::string payload = framed ? input.substr(aie::slam::io::kMapHeaderBytes) : input;
  std::string file(aie::slam::io::kMapFileMagic, sizeof aie::slam::io::kMapFileMagic);
  put_le(file, aie::slam::io::kMapFormatVersion, 4);
  put_le(file, 0, 4);
  put_le(file, payload.size(), 8);
  put_le(file, fnv1a64(payload), 8);
  decode(file + payload);
  return 0;
}
