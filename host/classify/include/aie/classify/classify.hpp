// `aie classify`: label image files with a classifier plugin (AquaVisNet by
// default), and, when the input folder has class subfolders (normal/
// lowlight/ turbid/ lowlight_turbid/), the accuracy and the confusion matrix.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "frame.pb.h"
#include "params.pb.h"
#include "plugin.pb.h"

namespace aie::classify {

// AquaVisNet's labels, the rows and columns of the confusion matrix.
extern const std::array<std::string, 4> kLabels;

// The label's position in kLabels; -1 for any other.
int label_index(const std::string& label);

// The class an image's path says it is: the first folder below `root` named
// like a label; -1 when there is none.
int truth_of(const std::string& file, const std::string& root);

bool has_class_subfolders(const std::string& dir);

// A classifier's parameters for images that are independent of one another:
// no temporal smoothing or frame skipping (every_n 1, window 1, hysteresis 0,
// each where the plugin declares it), then `model` when not empty (made
// absolute: the plugin also resolves relative paths against its own folder,
// and the user's path must mean what it means in their shell), then
// `overrides`, which win.
aie::v1::ParamSet independent_image_params(const aie::v1::PluginDescriptor& plugin, const std::string& model,
                                           const aie::v1::ParamSet& overrides);

// The images of an input: a file, a folder, or a folder of class subfolders
// (then searched recursively and labelled by their folder).
struct ImageSet {
  std::vector<std::string> files;
  std::string root;       // the folder the class subfolders are in
  bool labelled = false;  // the files' folders say their class
};
// Throws std::runtime_error "<input>: no images found", or naming a missing path.
ImageSet find_images(const std::string& input, bool recursive);

struct ImageResult {
  std::string path;
  bool read = false;  // false: missing or corrupt, not classified
  aie::v1::ClassifierResult result;
  int truth = -1;  // index in kLabels; -1 when unknown
};

struct Report {
  size_t images = 0;   // files in the set
  int unreadable = 0;  // of them, not classified
  std::array<std::array<long long, 4>, 4> confusion{};  // rows true, columns predicted
  long long with_truth = 0, correct = 0;
  long long other_labels = 0;  // with a truth, but a label outside kLabels
  double classify_ms = 0;      // in the classifier, over all images
  size_t classified() const { return images - static_cast<size_t>(unreadable); }
  double accuracy() const;        // of the images with a truth; NaN without
  double mean_ms_per_image() const;  // 0 without any classified
};

using ClassifyFn = std::function<aie::v1::ClassifierResult(const cv::Mat& bgr)>;
using ImageFn = std::function<void(const ImageResult& result, size_t done, size_t total)>;

// Reads and classifies every image in order; on_image sees each one (the
// unreadable too) as it is done.
Report classify_images(const ImageSet& set, const ClassifyFn& classify, const ImageFn& on_image = {});

// {path, label, probabilities[, truth]}, or {path, error} for an unreadable image.
std::string image_json(const ImageResult& r);
// "path  label  normal=0.9000  lowlight=0.1000"
std::string image_line(const ImageResult& r);
// With truth: images, accuracy, labels, the confusion matrix, mean ms;
// without: images classified and mean ms.
std::string summary_json(const Report& r);
// The accuracy and the confusion matrix as text; "" without truth.
std::string summary_text(const Report& r);

}  // namespace aie::classify
