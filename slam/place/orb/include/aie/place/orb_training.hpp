// ORB descriptors of image files, extracted as the SLAM core extracts them,
// to train a vocabulary on (aie train-vocabulary).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "aie/slam/feature/orb_extractor.hpp"

namespace aie::place {

struct ImageDescriptors {
  std::vector<cv::Mat> descriptor_sets;  // one N x 32 CV_8U per image read, in the order of the files
  std::vector<std::string> images;       // the file of each set
  std::vector<std::string> unreadable;   // files that are not an image OpenCV can decode
  size_t descriptors = 0;                // rows of all sets together
};

// Reads each file as BGR and extracts on its gray image (System::track's
// conversion) with `params`, on `threads` threads (0: the hardware's); the
// result does not depend on the thread count. progress(done, total) is
// called after each file, one call at a time.
ImageDescriptors extract_orb_descriptors(const std::vector<std::string>& files, const aie::slam::OrbParams& params,
                                         int threads = 0,
                                         const std::function<void(size_t done, size_t total)>& progress = {});

}  // namespace aie::place
