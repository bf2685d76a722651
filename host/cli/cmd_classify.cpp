// aie classify: label images with a classifier plugin (AquaVisNet by
// default): label and probabilities per image, and, when the input folder
// has class subfolders (normal/ lowlight/ turbid/ lowlight_turbid/), the
// accuracy and the confusion matrix.
#include <array>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <map>

#include <boost/filesystem.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aie/host/json.hpp"
#include "aie/host/plugin_instance.hpp"
#include "command.hpp"
#include "common.hpp"

namespace fs = boost::filesystem;
using aie::host::JsonObject;

namespace {

// AquaVisNet's labels, the rows and columns of the confusion matrix.
const std::array<std::string, 4> kLabels = {"normal", "lowlight", "turbid", "lowlight_turbid"};

int label_index(const std::string& s) {
  for (size_t i = 0; i < kLabels.size(); ++i)
    if (kLabels[i] == s) return static_cast<int>(i);
  return -1;
}

// The class an image's path says it is: the first folder below the input
// root named like a label; -1 when there is none.
int truth_of(const fs::path& file, const fs::path& root) {
  const fs::path rel = file.lexically_relative(root);
  for (auto it = rel.begin(); it != rel.end() && std::next(it) != rel.end(); ++it) {
    const int l = label_index(it->string());
    if (l >= 0) return l;
  }
  return -1;
}

bool has_class_subfolders(const fs::path& dir) {
  for (const auto& l : kLabels)
    if (fs::is_directory(dir / l)) return true;
  return false;
}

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

int run_classify(int argc, char** argv) {
  namespace po = aie::cli::po;
  po::options_description desc("aie classify");
  desc.add_options()("help,h", "show this help")(
      "input", po::value<std::string>()->required(),
      "an image file, a folder of images, or a folder of class subfolders (then accuracy is reported)")(
      "model", po::value<std::string>(), "ONNX model for the plugin's 'model' parameter (default: the shipped one)")(
      "plugin", po::value<std::string>()->default_value("aquavisnet"), "classifier plugin")(
      "param", po::value<std::vector<std::string>>()->composing(), "name=value for the plugin (repeatable)")(
      "recursive", "descend into subfolders (implied for a folder of class subfolders)")(
      "json", "one JSON record per image ({path, label, probabilities[, truth]}), then one summary record")(
      "quiet,q", "no progress line");
  aie::cli::add_plugin_options(desc);
  po::variables_map vm;
  int rc = 0;
  const std::string usage = "aie classify --input FILE|DIR [--model M.onnx] [--json]";
  if (!aie::cli::parse_command_line(argc, argv, desc, nullptr, vm, usage, &rc)) return rc;

  try {
    const std::string input = vm["input"].as<std::string>();
    const auto registry = aie::cli::make_registry(vm);
    const auto lib = registry.get(vm["plugin"].as<std::string>(), AIE_KIND_CLASSIFIER, "classify");
    aie::v1::ParamSet params;
    // Images are independent here: no temporal smoothing or frame skipping,
    // unless asked for with --param.
    if (declares(lib->descriptor(), "every_n")) *params.add_params() = int_param("every_n", 1);
    if (declares(lib->descriptor(), "window")) *params.add_params() = int_param("window", 1);
    if (declares(lib->descriptor(), "hysteresis")) *params.add_params() = int_param("hysteresis", 0);
    if (vm.count("model")) {
      aie::v1::Param m;
      m.set_name("model");
      // The plugin resolves relative paths against its own folder too; make
      // the user's path mean what it means in their shell.
      m.set_text(fs::absolute(vm["model"].as<std::string>()).string());
      *params.add_params() = m;
    }
    if (vm.count("param"))
      for (const auto& a : vm["param"].as<std::vector<std::string>>())
        *params.add_params() = aie::cli::parse_param_assignment(a);

    const bool labelled = fs::is_directory(input) && has_class_subfolders(input);
    const auto files = aie::cli::list_image_files(input, labelled || vm.count("recursive") > 0);
    if (files.empty()) throw std::runtime_error(input + ": no images found");
    const fs::path root = fs::is_directory(input) ? fs::path(input) : fs::path(input).parent_path();
    const bool json = vm.count("json") > 0;
    const bool progress = !vm.count("quiet") && aie::cli::stderr_is_terminal();

    std::array<std::array<long long, 4>, 4> confusion{};
    long long with_truth = 0, correct = 0, other_labels = 0;
    int failures = 0;
    double net_ms = 0;
    // The instance is made once: loading the model costs more than a frame.
    aie::host::Classifier classifier(lib, params);
    const auto t_start = std::chrono::steady_clock::now();
    for (size_t i = 0; i < files.size(); ++i) {
      const std::string& path = files[i];
      const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
      if (img.empty()) {
        ++failures;
        std::cerr << "aie classify: " << path << ": cannot read image (missing or corrupt); skipped\n";
        if (json) std::cout << JsonObject().add("path", path).add("error", "cannot read image").str() << '\n';
        continue;
      }
      const auto t0 = std::chrono::steady_clock::now();
      const aie::v1::ClassifierResult r = classifier.classify(img);
      net_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const int truth = labelled ? truth_of(fs::path(path), root) : -1;
      const int predicted = label_index(r.label());
      if (truth >= 0) {
        ++with_truth;
        correct += predicted == truth;
        if (predicted >= 0) ++confusion[truth][predicted];
        else ++other_labels;
      }
      if (json) {
        JsonObject probs;
        for (const auto& p : r.probabilities()) probs.add(p.label(), p.probability());
        JsonObject rec;
        rec.add("path", path).add("label", r.label()).add("probabilities", probs);
        if (truth >= 0) rec.add("truth", kLabels[truth]);
        std::cout << rec.str() << '\n';
      } else {
        std::cout << path << "  " << r.label();
        for (const auto& p : r.probabilities())
          std::cout << "  " << p.label() << "=" << std::fixed << std::setprecision(4) << p.probability();
        std::cout << '\n';
      }
      if (progress) {
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
        const double fps = (i + 1) / std::max(s, 1e-9);
        std::cerr << "\r" << (i + 1) << "/" << files.size() << " images, " << std::fixed << std::setprecision(1)
                  << fps << " img/s, ETA " << static_cast<int>((files.size() - i - 1) / std::max(fps, 1e-9))
                  << " s   " << std::flush;
      }
    }
    if (progress) std::cerr << '\n';
    const size_t classified = files.size() - static_cast<size_t>(failures);
    const double mean_ms = classified ? net_ms / static_cast<double>(classified) : 0.0;
    if (with_truth > 0) {
      const double accuracy = static_cast<double>(correct) / static_cast<double>(with_truth);
      if (json) {
        std::vector<std::string> rows;
        for (const auto& row : confusion) {
          std::string s = "[";
          for (size_t j = 0; j < row.size(); ++j) s += (j ? "," : "") + std::to_string(row[j]);
          rows.push_back(s + "]");
        }
        std::vector<std::string> names;
        for (const auto& l : kLabels) names.push_back(aie::host::json_escape(l));
        std::cout << JsonObject()
                         .add("images", static_cast<long long>(with_truth))
                         .add("accuracy", accuracy)
                         .add("labels", names)
                         .add("confusion_rows_true_columns_predicted", rows)
                         .add("mean_ms_per_image", mean_ms)
                         .str()
                  << '\n';
      } else {
        std::cout << "\naccuracy " << std::fixed << std::setprecision(2) << 100.0 * accuracy << "% (" << correct
                  << " of " << with_truth << ")\nconfusion (rows true, columns predicted):\n"
                  << std::left << std::setw(18) << "";
        for (const auto& l : kLabels) std::cout << std::right << std::setw(16) << l;
        std::cout << '\n';
        for (size_t t = 0; t < kLabels.size(); ++t) {
          std::cout << std::left << std::setw(18) << kLabels[t];
          for (size_t p = 0; p < kLabels.size(); ++p) std::cout << std::right << std::setw(16) << confusion[t][p];
          std::cout << '\n';
        }
        if (other_labels) std::cout << other_labels << " images got a label outside these four\n";
        std::cout << "mean " << std::setprecision(2) << mean_ms << " ms per image (plugin call)\n";
      }
    } else if (json) {
      std::cout << JsonObject().add("images", static_cast<long long>(classified)).add("mean_ms_per_image", mean_ms).str()
                << '\n';
    }
    if (failures) {
      std::cerr << "aie classify: " << failures << " of " << files.size() << " images could not be read\n";
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "aie classify: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

AIE_COMMAND(classify, "label images normal/lowlight/turbid/lowlight_turbid with AquaVisNet (accuracy for class folders)",
            run_classify)
