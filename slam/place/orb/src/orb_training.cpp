#include "aie/place/orb_training.hpp"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace aie::place {

ImageDescriptors extract_orb_descriptors(const std::vector<std::string>& files, const aie::slam::OrbParams& params,
                                         int threads, const std::function<void(size_t, size_t)>& progress) {
  const aie::slam::OrbExtractor extractor(params);
  std::vector<cv::Mat> sets(files.size());
  std::vector<char> readable(files.size(), 0);
  std::atomic<size_t> next{0};
  std::mutex progress_mutex;
  size_t done = 0;
  auto work = [&] {
    std::vector<cv::KeyPoint> keypoints;
    for (size_t i = next++; i < files.size(); i = next++) {
      // A decoder that throws on a damaged file makes it unreadable, not the end of the run.
      try {
        const cv::Mat image = cv::imread(files[i], cv::IMREAD_COLOR);
        if (!image.empty()) {
          cv::Mat gray;
          cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
          extractor.extract(gray, keypoints, sets[i]);
          readable[i] = 1;
        }
      } catch (const std::exception&) {
        sets[i].release();
      }
      if (progress) {
        const std::lock_guard<std::mutex> lock(progress_mutex);
        progress(++done, files.size());
      }
    }
  };
  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  const size_t workers = std::min<size_t>(threads > 0 ? static_cast<size_t>(threads) : hardware, std::max<size_t>(1, files.size()));
  std::vector<std::thread> pool;
  for (size_t w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();

  ImageDescriptors out;
  for (size_t i = 0; i < files.size(); ++i) {
    if (!readable[i]) {
      out.unreadable.push_back(files[i]);
      continue;
    }
    out.descriptors += static_cast<size_t>(sets[i].rows);
    out.descriptor_sets.push_back(std::move(sets[i]));
    out.images.push_back(files[i]);
  }
  return out;
}

}  // namespace aie::place
