// 256-bit descriptors as four 64-bit words, compared with popcount.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>

namespace aie::place::detail {

using Bits256 = std::array<uint64_t, 4>;

inline Bits256 load_bits(const uint8_t* bytes) {
  Bits256 b;
  std::memcpy(b.data(), bytes, sizeof b);
  return b;
}

inline int hamming(const uint64_t* a, const uint64_t* b) {
  return __builtin_popcountll(a[0] ^ b[0]) + __builtin_popcountll(a[1] ^ b[1]) +
         __builtin_popcountll(a[2] ^ b[2]) + __builtin_popcountll(a[3] ^ b[3]);
}

// FNV-1a 64, continuing from `state` (the offset basis to start).
inline constexpr uint64_t kFnvOffsetBasis = 0xcbf29ce484222325ull;
inline uint64_t fnv1a64(const uint8_t* data, size_t size, uint64_t state = kFnvOffsetBasis) {
  for (size_t i = 0; i < size; ++i) {
    state ^= data[i];
    state *= 0x100000001b3ull;
  }
  return state;
}

}  // namespace aie::place::detail
