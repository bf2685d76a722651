#include "aie/classify/classify.hpp"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

#include <boost/filesystem.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aie/dataset/sequence.hpp"
#include "aie/host/json.hpp"

namespace fs = boost::filesystem;
using aie::host::JsonObject;

namespace aie::classify {

const std::array<std::string, 4> kLabels = {"normal", "lowlight", "turbid", "lowlight_turbid"};

namespace {

bool declares(const aie::v1::PluginDescriptor& d, const std::string& name) {
  for (const auto& s : d.params())
    if (s.name() == name) return true;
  return false;
}

aie::v1::Param int_param(const std::string& name, long long v) {
  aie::v1::Param p;
  p.set_name(name);
  p.set_integer(v);
  return p;
}

}  // namespace

int label_index(const std::string& s) {
  for (size_t i = 0; i < kLabels.size(); ++i)
    if (kLabels[i] == s) return static_cast<int>(i);
  return -1;
}

int truth_of(const std::string& file, const std::string& root) {
  const fs::path rel = fs::path(file).lexically_relative(root);
  for (auto it = rel.begin(); it != rel.end() && std::next(it) != rel.end(); ++it) {
    const int l = label_index(it->string());
    if (l >= 0) return l;
  }
  return -1;
}

bool has_class_subfolders(const std::string& dir) {
  for (const auto& l : kLabels)
    if (fs::is_directory(fs::path(dir) / l)) return true;
  return false;
}

aie::v1::ParamSet independent_image_params(const aie::v1::PluginDescriptor& plugin, const std::string& model,
                                           const aie::v1::ParamSet& overrides) {
  aie::v1::ParamSet params;
  if (declares(plugin, "every_n")) *params.add_params() = int_param("every_n", 1);
  if (declares(plugin, "window")) *params.add_params() = int_param("window", 1);
  if (declares(plugin, "hysteresis")) *params.add_params() = int_param("hysteresis", 0);
  if (!model.empty()) {
    aie::v1::Param m;
    m.set_name("model");
    m.set_text(fs::absolute(model).string());
    *params.add_params() = m;
  }
  for (const auto& p : overrides.params()) *params.add_params() = p;
  return params;
}

ImageSet find_images(const std::string& input, bool recursive) {
  ImageSet set;
  set.labelled = fs::is_directory(input) && has_class_subfolders(input);
  set.files = aie::dataset::list_image_files(input, set.labelled || recursive);
  if (set.files.empty()) throw std::runtime_error(input + ": no images found");
  set.root = fs::is_directory(input) ? input : fs::path(input).parent_path().string();
  return set;
}

double Report::accuracy() const {
  return with_truth > 0 ? static_cast<double>(correct) / static_cast<double>(with_truth) : NAN;
}

double Report::mean_ms_per_image() const {
  return classified() ? classify_ms / static_cast<double>(classified()) : 0.0;
}

Report classify_images(const ImageSet& set, const ClassifyFn& classify, const ImageFn& on_image) {
  Report report;
  report.images = set.files.size();
  for (size_t i = 0; i < set.files.size(); ++i) {
    ImageResult r;
    r.path = set.files[i];
    const cv::Mat img = cv::imread(r.path, cv::IMREAD_COLOR);
    if (img.empty()) {
      ++report.unreadable;
      if (on_image) on_image(r, i + 1, set.files.size());
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    r.result = classify(img);
    report.classify_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r.read = true;
    r.truth = set.labelled ? truth_of(r.path, set.root) : -1;
    if (r.truth >= 0) {
      const int predicted = label_index(r.result.label());
      ++report.with_truth;
      report.correct += predicted == r.truth;
      if (predicted >= 0)
        ++report.confusion[r.truth][predicted];
      else
        ++report.other_labels;
    }
    if (on_image) on_image(r, i + 1, set.files.size());
  }
  return report;
}

std::string image_json(const ImageResult& r) {
  if (!r.read) return JsonObject().add("path", r.path).add("error", "cannot read image").str();
  JsonObject probs;
  for (const auto& p : r.result.probabilities()) probs.add(p.label(), p.probability());
  JsonObject rec;
  rec.add("path", r.path).add("label", r.result.label()).add("probabilities", probs);
  if (r.truth >= 0) rec.add("truth", kLabels[r.truth]);
  return rec.str();
}

std::string image_line(const ImageResult& r) {
  std::ostringstream o;
  o << r.path << "  " << r.result.label();
  for (const auto& p : r.result.probabilities())
    o << "  " << p.label() << "=" << std::fixed << std::setprecision(4) << p.probability();
  return o.str();
}

std::string summary_json(const Report& r) {
  if (r.with_truth == 0)
    return JsonObject()
        .add("images", static_cast<long long>(r.classified()))
        .add("mean_ms_per_image", r.mean_ms_per_image())
        .str();
  std::vector<std::string> rows;
  for (const auto& row : r.confusion) {
    std::string s = "[";
    for (size_t j = 0; j < row.size(); ++j) s += (j ? "," : "") + std::to_string(row[j]);
    rows.push_back(s + "]");
  }
  std::vector<std::string> names;
  for (const auto& l : kLabels) names.push_back(aie::host::json_escape(l));
  return JsonObject()
      .add("images", static_cast<long long>(r.with_truth))
      .add("accuracy", r.accuracy())
      .add("labels", names)
      .add("confusion_rows_true_columns_predicted", rows)
      .add("mean_ms_per_image", r.mean_ms_per_image())
      .str();
}

std::string summary_text(const Report& r) {
  if (r.with_truth == 0) return "";
  std::ostringstream o;
  o << "\naccuracy " << std::fixed << std::setprecision(2) << 100.0 * r.accuracy() << "% (" << r.correct << " of "
    << r.with_truth << ")\nconfusion (rows true, columns predicted):\n"
    << std::left << std::setw(18) << "";
  for (const auto& l : kLabels) o << std::right << std::setw(16) << l;
  o << '\n';
  for (size_t t = 0; t < kLabels.size(); ++t) {
    o << std::left << std::setw(18) << kLabels[t];
    for (size_t p = 0; p < kLabels.size(); ++p) o << std::right << std::setw(16) << r.confusion[t][p];
    o << '\n';
  }
  if (r.other_labels) o << r.other_labels << " images got a label outside these four\n";
  o << "mean " << std::setprecision(2) << r.mean_ms_per_image() << " ms per image (plugin call)\n";
  return o.str();
}

}  // namespace aie::classify
