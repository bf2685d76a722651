// Synthetic binary descriptors and small helpers for the place tests.
#pragma once

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace aie::place::test {

inline cv::Mat random_descriptors(int rows, std::mt19937& rng) {
  cv::Mat d(rows, 32, CV_8U);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 32; ++c) d.at<uint8_t>(r, c) = static_cast<uint8_t>(rng() & 0xff);
  return d;
}

// A copy of the 1 x 32 `centre` with `flips` distinct random bits inverted.
inline cv::Mat noisy_copy(const cv::Mat& centre, int flips, std::mt19937& rng) {
  cv::Mat d = centre.clone();
  std::vector<int> bits(256);
  for (int i = 0; i < 256; ++i) bits[i] = i;
  std::shuffle(bits.begin(), bits.end(), rng);
  for (int i = 0; i < flips; ++i) d.at<uint8_t>(0, bits[i] / 8) ^= static_cast<uint8_t>(1u << (bits[i] % 8));
  return d;
}

// Images whose descriptors are noisy copies of `centres` rows: image i holds
// `per_image` copies of each centre listed in members[i]; labels give the
// centre of every row.
struct ClusteredSet {
  std::vector<cv::Mat> images;
  std::vector<std::vector<int>> labels;
};

inline ClusteredSet clustered_set(const cv::Mat& centres, const std::vector<std::vector<int>>& members, int per_image,
                                  int flips, std::mt19937& rng) {
  ClusteredSet set;
  for (const auto& image_members : members) {
    cv::Mat image;
    std::vector<int> labels;
    for (int c : image_members)
      for (int j = 0; j < per_image; ++j) {
        image.push_back(noisy_copy(centres.row(c), flips, rng));
        labels.push_back(c);
      }
    set.images.push_back(image);
    set.labels.push_back(labels);
  }
  return set;
}

// FNV-1a 64, written here again from the format's description.
inline uint64_t fnv1a64(const uint8_t* data, size_t size) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t i = 0; i < size; ++i) h = (h ^ data[i]) * 0x100000001b3ull;
  return h;
}

// Rewrites the trailing hash so that a deliberately edited file passes the
// hash check and reaches the structural checks.
inline void reseal(std::vector<uint8_t>& bytes) {
  const uint64_t h = fnv1a64(bytes.data(), bytes.size() - 8);
  for (int i = 0; i < 8; ++i) bytes[bytes.size() - 8 + i] = static_cast<uint8_t>(h >> (8 * i));
}

inline void put_u32(std::vector<uint8_t>& bytes, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes[at + i] = static_cast<uint8_t>(v >> (8 * i));
}

}  // namespace aie::place::test
