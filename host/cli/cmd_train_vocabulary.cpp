// aie train-vocabulary: a place-recognition vocabulary from the ORB
// descriptors of every image under some folders (aie_place does the work).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "aie/camera/orbslam_settings.hpp"
#include "aie/place/orb_training.hpp"
#include "aie/place/train.hpp"
#include "aie/slam/config.hpp"
#include "command.hpp"
#include "common.hpp"

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int run_train_vocabulary(int argc, char** argv) {
  namespace po = aie::cli::po;
  std::vector<std::string> dirs;
  std::string out;
  int levels = 5, branching = 10, features = aie::slam::Config{}.features, every = 1, threads = 0;
  size_t max_images = 0;
  uint64_t seed = 1;
  po::options_description desc("aie train-vocabulary");
  desc.add_options()("help,h", "show this help")(
      "images", po::value(&dirs)->multitoken()->required(), "folders whose image files (all subfolders too) train it")(
      "out", po::value(&out)->required(), "vocabulary file to write")(
      "levels", po::value(&levels)->default_value(5), "tree depth L (1-8)")(
      "branching", po::value(&branching)->default_value(10), "children per node k (2-64)")(
      "features", po::value(&features)->default_value(features), "ORB features per image (the SLAM's default)")(
      "every", po::value(&every)->default_value(1), "take every K-th image of each folder (sorted by name)")(
      "max-images", po::value(&max_images)->default_value(0), "at most N images, evenly spread over all (0: no limit)")(
      "seed", po::value(&seed)->default_value(1), "seed of the clustering: the same images and seed give the same file")(
      "threads", po::value(&threads)->default_value(0), "threads (0: every core); the file does not depend on it")(
      "quiet,q", "no progress output");
  po::variables_map vm;
  int rc = 0;
  const std::string usage =
      "aie train-vocabulary --images DIR... --out FILE [--levels 5] [--branching 10] [--features 1000] [--every K] "
      "[--max-images N] [--seed S] [--threads N] [--quiet]";
  if (!aie::cli::parse_command_line(argc, argv, desc, nullptr, vm, usage, &rc)) return rc;
  const auto& limits = aie::camera::kOrbSettingLimits;
  if (features < limits.min_features || features > limits.max_features) {
    std::cerr << "aie train-vocabulary: --features " << features << " is outside [" << limits.min_features << ", "
              << limits.max_features << "]\n";
    return 2;
  }
  if (levels < 1 || levels > 8 || branching < 2 || branching > 64) {
    std::cerr << "aie train-vocabulary: --levels must be in [1, 8] and --branching in [2, 64]\n";
    return 2;
  }
  if (every < 1 || threads < 0) {
    std::cerr << "aie train-vocabulary: --every must be >= 1 and --threads >= 0\n";
    return 2;
  }
  const bool progress = vm.count("quiet") == 0 && aie::cli::stderr_is_terminal();

  std::vector<std::string> files;
  for (const auto& dir : dirs) {
    std::vector<std::string> found;
    try {
      found = aie::cli::list_image_files(dir, true);
    } catch (const std::exception& e) {
      std::cerr << "aie train-vocabulary: " << e.what() << '\n';
      return 1;
    }
    if (found.empty()) {
      std::cerr << "aie train-vocabulary: " << dir << ": no image files (png, jpg, bmp, tif, ppm, pgm) under it\n";
      return 1;
    }
    for (size_t i = 0; i < found.size(); i += static_cast<size_t>(every)) files.push_back(found[i]);
  }
  if (max_images > 0 && files.size() > max_images) {
    std::vector<std::string> spread;
    for (size_t i = 0; i < max_images; ++i) spread.push_back(files[i * files.size() / max_images]);
    files = std::move(spread);
  }

  const aie::slam::Config config;
  aie::slam::OrbParams orb;
  orb.features = features;
  orb.levels = config.levels;
  orb.scale_factor = config.scale_factor;
  orb.ini_fast = config.ini_fast;
  orb.min_fast = config.min_fast;
  const auto extract_start = std::chrono::steady_clock::now();
  const aie::place::ImageDescriptors extracted =
      aie::place::extract_orb_descriptors(files, orb, threads, [&](size_t done, size_t total) {
        if (progress) std::fprintf(stderr, "\r  ORB features: image %zu/%zu   ", done, total);
      });
  if (progress) std::fprintf(stderr, "\n");
  const double extract_s = seconds_since(extract_start);
  for (const auto& path : extracted.unreadable)
    std::cerr << "aie train-vocabulary: " << path << ": cannot read the image, skipped\n";
  if (extracted.descriptors == 0) {
    std::cerr << "aie train-vocabulary: no ORB features in the " << extracted.images.size() << " images read\n";
    return 1;
  }

  aie::place::TrainingParams params;
  params.levels = levels;
  params.branching = branching;
  params.seed = seed;
  params.threads = threads;
  params.progress = [&](int done, int total) {
    if (progress)
      std::fprintf(stderr, "\r  clustering and weighting: step %d/%d   %s", done, total, done == total ? "\n" : "");
  };
  const auto train_start = std::chrono::steady_clock::now();
  aie::place::Vocabulary vocabulary;
  try {
    vocabulary = aie::place::train_vocabulary(extracted.descriptor_sets, params);
  } catch (const std::invalid_argument& e) {
    std::cerr << "aie train-vocabulary: " << e.what() << '\n';
    return 2;
  }
  const double train_s = seconds_since(train_start);
  try {
    std::error_code ignored;  // save() names the file if its folder still cannot be made
    const std::filesystem::path parent = std::filesystem::path(out).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ignored);
    vocabulary.save(out);
  } catch (const aie::place::VocabularyError& e) {
    std::cerr << "aie train-vocabulary: " << e.what() << '\n';
    return 1;
  }
  std::printf("%s: k=%d L=%d, %zu nodes, %zu words, hash %016llx\n", out.c_str(), vocabulary.branching(),
              vocabulary.levels(), vocabulary.node_count(), vocabulary.word_count(),
              static_cast<unsigned long long>(vocabulary.hash()));
  std::printf("%zu images read (%zu unreadable, skipped), %zu descriptors; extraction %.1f s, training %.1f s\n",
              extracted.images.size(), extracted.unreadable.size(), extracted.descriptors, extract_s, train_s);
  return 0;
}

}  // namespace

// AIE_COMMAND pastes the name into an identifier, which a hyphen breaks.
static const ::aie::cli::Registrar train_vocabulary_registrar(
    "train-vocabulary", "a place-recognition vocabulary (bag of binary words) from the ORB features of image folders",
    run_train_vocabulary);
