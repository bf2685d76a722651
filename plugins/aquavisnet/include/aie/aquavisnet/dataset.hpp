// Labelled image folders: root/<label>/**/*.{png,jpg,jpeg,bmp,tif,tiff} with
// <label> one of normal, lowlight, turbid, lowlight_turbid (the layout the
// simulator's --classifier-set writes, and the one a user's own mission
// images should be sorted into).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "aie/aquavisnet/model.hpp"

namespace aie::aquavisnet {

struct LabelledImage {
  std::string path;
  int label = -1;
};

struct LabelledFolder {
  std::vector<LabelledImage> images;              // sorted by path within each class
  std::array<int64_t, kNumClasses> counts{};      // images per class
  std::vector<std::string> ignored_dirs;          // subfolders that are not a label
};

// Throws std::runtime_error when root is not a folder or holds no image
// under any label folder.
LabelledFolder scan_labelled_folder(const std::string& root);

bool is_image_file(const std::string& path);

// A class-balanced split: every class that has images contributes the same
// number n = min count (capped by max_per_class when > 0); of those,
// round(n * val_fraction) go to validation, the rest to training, chosen by
// a seeded shuffle. Classes without images are left out (and listed).
struct Split {
  std::vector<LabelledImage> train, val;
  int64_t per_class_train = 0, per_class_val = 0;
  int64_t unused = 0;                             // images left out to keep the balance
  std::vector<std::string> missing_classes;
};
Split balanced_split(const LabelledFolder& folder, double val_fraction, uint64_t seed, int64_t max_per_class = 0);

}  // namespace aie::aquavisnet
