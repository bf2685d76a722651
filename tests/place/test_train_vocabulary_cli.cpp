// End to end: `aie train-vocabulary` as a user runs it, on images written to
// a temporary folder.
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sys/wait.h>

#include "aie/place/vocabulary.hpp"

namespace fs = boost::filesystem;

namespace {

struct Output {
  int status = -1;
  std::string text;  // stdout and stderr
};

Output run(const std::string& args) {
  const std::string cmd = std::string(AIE_BINARY_DIR) + "/bin/aie train-vocabulary " + args + " 2>&1";
  Output out;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.text.append(buf, n);
  const int status = pclose(pipe);
  out.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p.string(), std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class TrainVocabularyCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fs::unique_path("aie-train-vocabulary-%%%%%%%%");
    fs::create_directories(dir_ / "images" / "deeper");
    fs::create_directories(dir_ / "empty");
    cv::RNG rng(8);
    for (int i = 0; i < 4; ++i) {
      cv::Mat img(240, 320, CV_8UC3);
      rng.fill(img, cv::RNG::UNIFORM, 0, 255);
      cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
      const fs::path where = dir_ / "images" / (i < 2 ? "" : "deeper") / ("frame" + std::to_string(i) + ".png");
      ASSERT_TRUE(cv::imwrite(where.string(), img));
    }
    std::ofstream((dir_ / "images" / "deeper" / "broken.jpg").string()) << "not a JPEG";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(TrainVocabularyCli, TrainsOnEveryImageBelowTheFolderAndNamesTheUnreadable) {
  const fs::path out = dir_ / "out" / "v.aievoc";
  const Output r = run("--images " + (dir_ / "images").string() + " --out " + out.string() +
                       " --levels 3 --seed 4 --quiet");
  ASSERT_EQ(r.status, 0) << r.text;
  EXPECT_NE(r.text.find("4 images read (1 unreadable, skipped)"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find((dir_ / "images" / "deeper" / "broken.jpg").string() + ": cannot read the image, skipped"),
            std::string::npos)
      << r.text;
  const aie::place::Vocabulary v = aie::place::Vocabulary::load(out.string());
  EXPECT_EQ(v.branching(), 10);
  EXPECT_EQ(v.levels(), 3);
  EXPECT_GT(v.word_count(), 100u);

  // The same images and seed give the same file, on one thread or two.
  const fs::path again = dir_ / "again.aievoc";
  ASSERT_EQ(run("--images " + (dir_ / "images").string() + " --out " + again.string() +
                " --levels 3 --seed 4 --threads 1 --quiet")
                .status,
            0);
  EXPECT_EQ(file_bytes(out), file_bytes(again));
}

TEST_F(TrainVocabularyCli, RefusesAFolderWithoutImagesNamingIt) {
  const Output r = run("--images " + (dir_ / "images").string() + " " + (dir_ / "empty").string() + " --out " +
                       (dir_ / "v.aievoc").string());
  EXPECT_EQ(r.status, 1) << r.text;
  EXPECT_NE(r.text.find((dir_ / "empty").string() + ": no image files"), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(dir_ / "v.aievoc"));
}

TEST_F(TrainVocabularyCli, RefusesBadOptionsAsUsageErrors) {
  const std::string images = " --images " + (dir_ / "images").string() + " --out " + (dir_ / "v.aievoc").string();
  EXPECT_EQ(run(images + " --levels 9").status, 2);
  EXPECT_EQ(run(images + " --features 5").status, 2);
  EXPECT_EQ(run("--out x.aievoc").status, 2);
}

}  // namespace
