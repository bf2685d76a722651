// The binary vocabulary format's constants and its content hash, shared by
// the reader, the writer and the constructor.
#pragma once

#include <cstddef>
#include <cstdint>

namespace aie::place {
class Vocabulary;
}

namespace aie::place::detail {

inline constexpr char kMagic[8] = {'A', 'I', 'E', 'V', 'O', 'C', 'A', 'B'};
inline constexpr uint32_t kFormatVersion = 1;
inline constexpr uint32_t kDescriptorBits = 256;
inline constexpr size_t kHeaderBytes = 40;  // magic, then 8 little-endian uint32
inline constexpr size_t kHashBytes = 8;
inline constexpr uint32_t kNoParent = 0xffffffffu;  // the root's parent field
inline constexpr int kMaxBranching = 255;
inline constexpr int kMaxLevels = 16;
inline constexpr size_t kMaxNodes = size_t{1} << 28;

// FNV-1a 64 of everything serialize() writes before the hash field.
uint64_t content_hash(const Vocabulary& vocabulary);

}  // namespace aie::place::detail
