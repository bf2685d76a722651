#include "aie/aquavisnet/dataset.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>

namespace fs = std::filesystem;

namespace aie::aquavisnet {

bool is_image_file(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff";
}

LabelledFolder scan_labelled_folder(const std::string& root) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw std::runtime_error("'" + root + "' is not a folder");
  LabelledFolder out;
  std::vector<fs::path> subdirs;
  for (const auto& e : fs::directory_iterator(root)) {
    if (e.is_directory()) subdirs.push_back(e.path());
  }
  std::sort(subdirs.begin(), subdirs.end());
  for (const auto& d : subdirs) {
    const int label = label_index(d.filename().string());
    if (label < 0) {
      out.ignored_dirs.push_back(d.string());
      continue;
    }
    std::vector<std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(d))
      if (e.is_regular_file() && is_image_file(e.path().string())) files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    for (auto& f : files) out.images.push_back({std::move(f), label});
    out.counts[label] += static_cast<int64_t>(files.size());
  }
  if (out.images.empty()) {
    std::string names;
    for (const auto& l : labels()) names += (names.empty() ? "" : ", ") + l;
    throw std::runtime_error("'" + root + "' holds no images in class subfolders (" + names + ")");
  }
  return out;
}

Split balanced_split(const LabelledFolder& folder, double val_fraction, uint64_t seed, int64_t max_per_class) {
  if (!(val_fraction >= 0.0 && val_fraction < 1.0)) throw std::invalid_argument("validation fraction must be in [0, 1)");
  Split s;
  int64_t n = -1;
  for (int c = 0; c < kNumClasses; ++c) {
    if (folder.counts[c] == 0) {
      s.missing_classes.push_back(labels()[c]);
      continue;
    }
    n = n < 0 ? folder.counts[c] : std::min(n, folder.counts[c]);
  }
  if (n <= 0) throw std::invalid_argument("no class has images");
  if (max_per_class > 0) n = std::min(n, max_per_class);
  s.per_class_val = static_cast<int64_t>(std::llround(static_cast<double>(n) * val_fraction));
  s.per_class_train = n - s.per_class_val;
  if (s.per_class_train < 1) throw std::invalid_argument("the split leaves no training image per class");
  std::mt19937_64 rng(seed);
  for (int c = 0; c < kNumClasses; ++c) {
    std::vector<LabelledImage> mine;
    for (const auto& im : folder.images)
      if (im.label == c) mine.push_back(im);
    if (mine.empty()) continue;
    std::shuffle(mine.begin(), mine.end(), rng);
    for (int64_t i = 0; i < n; ++i) (i < s.per_class_val ? s.val : s.train).push_back(mine[i]);
    s.unused += static_cast<int64_t>(mine.size()) - n;
  }
  return s;
}

}  // namespace aie::aquavisnet
