// The vocabulary on real images: ORB descriptors of image files for
// training, and scores that tell a view of the same place from another place.
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/place/orb_training.hpp"
#include "aie/place/vocabulary.hpp"
#include "aie/slam/feature/orb_extractor.hpp"

namespace fs = boost::filesystem;

namespace aie::place {
namespace {

BowVector words_of(const Vocabulary& v, const cv::Mat& bgr) {
  const aie::slam::OrbExtractor extractor(aie::slam::OrbParams{});
  cv::Mat gray, descriptors;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  std::vector<cv::KeyPoint> keypoints;
  extractor.extract(gray, keypoints, descriptors);
  return v.transform(descriptors);
}

// The same view a little moved: 3 degrees about the centre, 6 and 4 pixels across.
cv::Mat moved(const cv::Mat& image) {
  cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(image.cols / 2.0f, image.rows / 2.0f), 3.0, 1.0);
  m.at<double>(0, 2) += 6;
  m.at<double>(1, 2) += 4;
  cv::Mat out;
  cv::warpAffine(image, out, m, image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

// Photographs none of the shipped vocabulary's training images come from.
std::vector<std::string> held_out_photos() {
  std::vector<std::string> files;
  const fs::path dir = fs::path(AIE_SHARED_DATA_DIR) / "underwater" / "DCP_refs_8" / "Input";
  boost::system::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".jpg") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(PlaceOnRealImages, AMovedViewScoresAboveEveryOtherPhotograph) {
  const std::vector<std::string> files = held_out_photos();
  if (files.size() < 4) GTEST_SKIP() << "needs the photographs of " << AIE_SHARED_DATA_DIR << "/underwater/DCP_refs_8/Input";
  const Vocabulary v = Vocabulary::load(AIE_SHIPPED_VOCABULARY);
  std::vector<BowVector> originals, views;
  for (const auto& f : files) {
    const cv::Mat image = cv::imread(f, cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty()) << f;
    originals.push_back(words_of(v, image));
    views.push_back(words_of(v, moved(image)));
  }
  for (size_t i = 0; i < files.size(); ++i) {
    const double same_place = v.score(originals[i], views[i]);
    double best_other = 0;
    for (size_t j = 0; j < files.size(); ++j)
      if (j != i) best_other = std::max(best_other, v.score(originals[i], originals[j]));
    EXPECT_GT(same_place, best_other) << files[i];
    EXPECT_NEAR(v.score(originals[i], originals[i]), 1.0, 1e-9);
  }
}

TEST(OrbTraining, ReadsEveryImageAndNamesTheUnreadable) {
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("aie-place-orb-%%%%%%%%");
  fs::create_directories(dir);
  cv::Mat textured(240, 320, CV_8UC3);
  cv::RNG rng(3);
  rng.fill(textured, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(textured, textured, cv::Size(5, 5), 1.5);
  const std::string good = (dir / "a.png").string(), broken = (dir / "b.png").string();
  ASSERT_TRUE(cv::imwrite(good, textured));
  std::ofstream(broken) << "not an image";
  std::vector<size_t> reported;
  const ImageDescriptors got = extract_orb_descriptors({good, broken, good}, aie::slam::OrbParams{}, 2,
                                                       [&](size_t done, size_t total) {
                                                         EXPECT_EQ(total, 3u);
                                                         reported.push_back(done);
                                                       });
  EXPECT_EQ(reported, (std::vector<size_t>{1, 2, 3}));
  ASSERT_EQ(got.unreadable, (std::vector<std::string>{broken}));
  ASSERT_EQ(got.images, (std::vector<std::string>{good, good}));
  ASSERT_EQ(got.descriptor_sets.size(), 2u);
  EXPECT_GT(got.descriptor_sets[0].rows, 100);
  EXPECT_EQ(got.descriptor_sets[0].cols, 32);
  EXPECT_EQ(cv::norm(got.descriptor_sets[0], got.descriptor_sets[1], cv::NORM_HAMMING), 0.0);
  EXPECT_EQ(got.descriptors, static_cast<size_t>(2 * got.descriptor_sets[0].rows));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aie::place
