// End-to-end (label e2e): the shipped model on real underwater photographs.
//  1. Degraded real images: clear real images (EUVP references, RUIE UIQS
//     grade A, RUIE UCCS) degraded by the tests' known water model into the
//     four classes. The set is also written to
//     <build>/classifier_degraded_real/<label>/ so that
//     `aie classify --input <build>/classifier_degraded_real` and
//     `aie train-classifier --init ... --data ...` (fine-tuning) can use it.
//  2. OceanDark 2.0: real deep-sea frames under artificial light; they
//     should come out as lowlight or lowlight_turbid.
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include <opencv2/imgcodecs.hpp>

#include "aie/aquavisnet/model.hpp"
#include "plugin_abi.hpp"
#include "test_images.hpp"

namespace fs = std::filesystem;
using namespace aie::test;

namespace {

// The built plugin, loaded by the host's loader.
aie::host::PluginLibraryPtr aquavisnet() { return built_plugin("aquavisnet"); }

const fs::path kUnderwater = fs::path(AIE_SHARED_DATA_DIR) / "underwater";

std::vector<fs::path> images_in(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) {
      const std::string ext = e.path().extension().string();
      if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".JPG" || ext == ".PNG") out.push_back(e.path());
    }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST(AquaVisNetReal, DegradedRealImagesAccuracy) {
  if (!fs::is_directory(kUnderwater)) GTEST_SKIP() << "shared data not found at " << kUnderwater << " (AIE_SHARED_DATA_DIR)";
  std::vector<fs::path> bases;
  for (const char* sub : {"EUVP_test/GTr_A", "RUIE/UIQS/A", "RUIE/UCCS"})
    for (auto& p : images_in(kUnderwater / sub)) bases.push_back(p);
  ASSERT_GT(bases.size(), 50u);
  const fs::path out = fs::path(AIE_BINARY_DIR) / "classifier_degraded_real";
  fs::remove_all(out);
  for (const auto& l : aie::aquavisnet::labels()) fs::create_directories(out / l);

  AbiInstance inst(aquavisnet(), params_with({integer("window", 1), number("hysteresis", 0.0), integer("every_n", 1)}));
  ASSERT_TRUE(inst.ok()) << inst.created().error;
  aie::aquavisnet::Confusion confusion;
  for (size_t i = 0; i < bases.size(); ++i) {
    const cv::Mat img = cv::imread(bases[i].string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << bases[i];
    for (int c = 0; c < aie::aquavisnet::kNumClasses; ++c) {
      const std::string& label = aie::aquavisnet::labels()[c];
      const cv::Mat degraded = c == 0 ? img : degrade(img, label, i);
      char name[32];
      std::snprintf(name, sizeof name, "%04zu.png", i);
      cv::imwrite((out / label / name).string(), degraded);
      confusion.add(c, aie::aquavisnet::label_index(inst.classify(degraded).label()));
    }
  }
  std::cout << "degraded real images: " << confusion.total() << " (" << bases.size() << " real images x 4 classes), accuracy "
            << 100.0 * confusion.accuracy() << "%\nconfusion (rows true, columns predicted):\n";
  for (const auto& row : confusion.counts) {
    for (auto v : row) std::cout << "  " << v;
    std::cout << '\n';
  }
  std::cout << "written to " << out << '\n';
  // A floor below the measured 93.5% (README; the model trained on the
  // simulator alone gave 53.8%): this water model is simpler than the one the
  // shipped model was trained through, so the figure says how well it
  // carries over to another degradation of real photographs. Caveat: 3 in 4
  // of these photographs were in its training set, seen through the
  // simulator's water (the photograph-disjoint figure is in the README).
  EXPECT_GE(confusion.accuracy(), 0.85);
}

TEST(AquaVisNetReal, OceanDarkFramesAreLowLight) {
  const fs::path dir = kUnderwater / "OceanDark2" / "images";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "shared data not found at " << dir << " (AIE_SHARED_DATA_DIR)";
  AbiInstance inst(aquavisnet(), params_with({integer("window", 1), number("hysteresis", 0.0), integer("every_n", 1)}));
  ASSERT_TRUE(inst.ok()) << inst.created().error;
  int dark = 0, total = 0;
  std::array<int, 4> counts{};
  for (const auto& p : images_in(dir)) {
    const cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << p;
    const int l = aie::aquavisnet::label_index(inst.classify(img).label());
    ++counts[l];
    dark += l == 1 || l == 3;
    ++total;
  }
  std::cout << "OceanDark2: " << total << " frames: normal " << counts[0] << ", lowlight " << counts[1] << ", turbid "
            << counts[2] << ", lowlight_turbid " << counts[3] << "\n";
  ASSERT_GT(total, 0);
  // Measured 76 of 92 (README); never trained on.
  EXPECT_GE(dark, total * 3 / 4) << dark << " of " << total << " labelled lowlight or lowlight_turbid";
}
