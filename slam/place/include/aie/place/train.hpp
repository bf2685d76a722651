// Training a vocabulary: hierarchical k-majority clustering of binary
// descriptors (DBoW2's scheme) and TF-IDF weights from the training images.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include <opencv2/core.hpp>

#include "aie/place/vocabulary.hpp"

namespace aie::place {

struct TrainingParams {
  int branching = 10;  // k, 2-64
  int levels = 5;      // L, 1-8
  Weighting weighting = Weighting::kTfIdf;
  uint64_t seed = 1;   // the same seed and descriptors give the same vocabulary
  int max_iterations = 10;  // k-majority rounds per node when the assignment keeps changing
  int threads = 0;     // 0: the hardware's; the result does not depend on it
  // Called from the calling thread after each level and while weighting:
  // (step done, steps in all), levels + 1 steps.
  std::function<void(int done, int total)> progress;
};

// descriptor_sets: one N x 32 CV_8U matrix per training image (an empty one
// counts as an image without features). Throws std::invalid_argument for
// parameters out of range, another matrix type or no descriptors at all.
Vocabulary train_vocabulary(const std::vector<cv::Mat>& descriptor_sets, const TrainingParams& params);

}  // namespace aie::place
