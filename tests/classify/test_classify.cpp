// host/classify without a plugin: which class a file's folder says, the
// parameters for independent images, the accuracy and confusion counts, and
// the records `aie classify` prints.
#include "aie/classify/classify.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include <boost/filesystem.hpp>
#include <opencv2/imgcodecs.hpp>

namespace fs = boost::filesystem;
using namespace aie::classify;

namespace {

struct TempDir {
  fs::path path = fs::temp_directory_path() / fs::unique_path("aie-classify-%%%%-%%%%");
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    boost::system::error_code ec;
    fs::remove_all(path, ec);
  }
};

void write_gray(const fs::path& file, int level) {
  fs::create_directories(file.parent_path());
  ASSERT_TRUE(cv::imwrite(file.string(), cv::Mat(24, 32, CV_8UC3, cv::Scalar::all(level))));
}

// "lowlight" under a mean level of 60, else "normal"; "green" for a level of 200.
aie::v1::ClassifierResult by_brightness(const cv::Mat& bgr) {
  const double mean = cv::mean(bgr)[0];
  aie::v1::ClassifierResult r;
  r.set_label(mean == 200 ? "green" : mean < 60 ? "lowlight" : "normal");
  auto* p = r.add_probabilities();
  p->set_label("normal");
  p->set_probability(mean < 60 ? 0.25 : 0.75);
  p = r.add_probabilities();
  p->set_label("lowlight");
  p->set_probability(mean < 60 ? 0.75 : 0.25);
  return r;
}

const aie::v1::Param* last_named(const aie::v1::ParamSet& ps, const std::string& name) {
  const aie::v1::Param* found = nullptr;
  for (const auto& p : ps.params())
    if (p.name() == name) found = &p;
  return found;
}

}  // namespace

TEST(Classify, TheFirstFolderNamedLikeALabelIsTheTruth) {
  EXPECT_EQ(truth_of("/set/turbid/a.png", "/set"), 2);
  EXPECT_EQ(truth_of("/set/dive3/lowlight_turbid/x/a.png", "/set"), 3);
  EXPECT_EQ(truth_of("/set/lowlight/normal/a.png", "/set"), 1);
  // A file named like a label is not a folder, and the root's own name does not count.
  EXPECT_EQ(truth_of("/set/normal.png", "/set"), -1);
  EXPECT_EQ(truth_of("/normal/a.png", "/normal"), -1);
  EXPECT_EQ(label_index("lowlight_turbid"), 3);
  EXPECT_EQ(label_index("murky"), -1);
}

TEST(Classify, AFolderOfClassSubfoldersIsSearchedThroughAndLabelled) {
  TempDir d;
  write_gray(d.path / "normal" / "a.png", 120);
  write_gray(d.path / "lowlight" / "dive" / "b.png", 20);
  const auto labelled = find_images(d.path.string(), false);
  EXPECT_TRUE(labelled.labelled);
  EXPECT_EQ(labelled.files.size(), 2u);

  write_gray(d.path / "plain" / "c.png", 120);
  write_gray(d.path / "plain" / "deeper" / "d.png", 120);
  const auto plain = find_images((d.path / "plain").string(), false);
  EXPECT_FALSE(plain.labelled);
  EXPECT_EQ(plain.files.size(), 1u);
  EXPECT_EQ(find_images((d.path / "plain").string(), true).files.size(), 2u);

  const auto one = find_images((d.path / "plain" / "c.png").string(), false);
  EXPECT_EQ(one.files.size(), 1u);
  EXPECT_EQ(one.root, (d.path / "plain").string());

  fs::create_directories(d.path / "empty");
  try {
    find_images((d.path / "empty").string(), false);
    ADD_FAILURE() << "an empty folder was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("empty: no images found"), std::string::npos) << e.what();
  }
}

TEST(Classify, CountsTheConfusionTheOtherLabelsAndTheUnreadable) {
  TempDir d;
  write_gray(d.path / "normal" / "a.png", 120);
  write_gray(d.path / "normal" / "b.png", 30);  // a dark "normal": wrong
  write_gray(d.path / "normal" / "c.png", 200);  // a label outside the four
  write_gray(d.path / "lowlight" / "d.png", 20);
  std::ofstream((d.path / "lowlight" / "e.png").string()) << "not an image";
  const auto set = find_images(d.path.string(), false);
  ASSERT_EQ(set.files.size(), 5u);

  std::vector<std::string> seen;
  std::vector<size_t> done;
  const Report r = classify_images(set, by_brightness, [&](const ImageResult& i, size_t n, size_t total) {
    seen.push_back(fs::path(i.path).filename().string() + (i.read ? "" : "!"));
    done.push_back(n);
    EXPECT_EQ(total, 5u);
  });
  EXPECT_EQ(seen, (std::vector<std::string>{"d.png", "e.png!", "a.png", "b.png", "c.png"}));
  EXPECT_EQ(done, (std::vector<size_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(r.images, 5u);
  EXPECT_EQ(r.unreadable, 1);
  EXPECT_EQ(r.classified(), 4u);
  EXPECT_EQ(r.with_truth, 4);
  EXPECT_EQ(r.correct, 2);
  EXPECT_EQ(r.other_labels, 1);
  EXPECT_DOUBLE_EQ(r.accuracy(), 0.5);
  EXPECT_EQ(r.confusion[0][0], 1);  // normal as normal
  EXPECT_EQ(r.confusion[0][1], 1);  // normal as lowlight
  EXPECT_EQ(r.confusion[1][1], 1);  // lowlight as lowlight
  long long total = 0;
  for (const auto& row : r.confusion)
    for (long long c : row) total += c;
  EXPECT_EQ(total, 3);  // the "green" image has a truth but no column
}

TEST(Classify, ImagesWithoutClassFoldersHaveNoAccuracy) {
  TempDir d;
  write_gray(d.path / "a.png", 120);
  const Report r = classify_images(find_images(d.path.string(), false), by_brightness);
  EXPECT_EQ(r.with_truth, 0);
  EXPECT_TRUE(std::isnan(r.accuracy()));
  EXPECT_EQ(summary_text(r), "");
  const std::string json = summary_json(r);
  EXPECT_EQ(json.rfind("{\"images\":1,\"mean_ms_per_image\":", 0), 0u) << json;
}

TEST(Classify, IndependentImagesGetNoSmoothingUnlessTheUserAsks) {
  aie::v1::PluginDescriptor plugin;
  plugin.add_params()->set_name("every_n");
  plugin.add_params()->set_name("window");
  plugin.add_params()->set_name("model");
  aie::v1::ParamSet overrides;
  auto* w = overrides.add_params();
  w->set_name("window");
  w->set_integer(3);
  const auto ps = independent_image_params(plugin, "models/m.onnx", overrides);
  ASSERT_NE(last_named(ps, "every_n"), nullptr);
  EXPECT_EQ(last_named(ps, "every_n")->integer(), 1);
  EXPECT_EQ(last_named(ps, "window")->integer(), 3);  // the user's, after the default
  EXPECT_EQ(last_named(ps, "hysteresis"), nullptr);   // not declared by this plugin
  ASSERT_NE(last_named(ps, "model"), nullptr);
  EXPECT_EQ(last_named(ps, "model")->text(), fs::absolute("models/m.onnx").string());
  EXPECT_EQ(last_named(independent_image_params(plugin, "", {}), "model"), nullptr);
}

TEST(Classify, RecordsAndSummaryAsPrinted) {
  ImageResult r;
  r.path = "set/lowlight/a.png";
  r.read = true;
  r.truth = 1;
  r.result = by_brightness(cv::Mat(2, 2, CV_8UC3, cv::Scalar::all(10)));
  EXPECT_EQ(image_json(r),
            "{\"path\":\"set/lowlight/a.png\",\"label\":\"lowlight\",\"probabilities\":{\"normal\":0.25,"
            "\"lowlight\":0.75},\"truth\":\"lowlight\"}");
  EXPECT_EQ(image_line(r), "set/lowlight/a.png  lowlight  normal=0.2500  lowlight=0.7500");
  r.read = false;
  EXPECT_EQ(image_json(r), "{\"path\":\"set/lowlight/a.png\",\"error\":\"cannot read image\"}");

  Report rep;
  rep.images = 4;
  rep.with_truth = 4;
  rep.correct = 3;
  rep.confusion[0][0] = 2;
  rep.confusion[2][0] = 1;
  rep.confusion[2][2] = 1;
  rep.classify_ms = 10;
  const std::string text = summary_text(rep);
  EXPECT_NE(text.find("accuracy 75.00% (3 of 4)"), std::string::npos) << text;
  EXPECT_NE(text.find("turbid                           1               0               1               0\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("mean 2.50 ms per image"), std::string::npos) << text;
  EXPECT_EQ(summary_json(rep),
            "{\"images\":4,\"accuracy\":0.75,\"labels\":[\"normal\",\"lowlight\",\"turbid\",\"lowlight_turbid\"],"
            "\"confusion_rows_true_columns_predicted\":[[2,0,0,0],[0,0,0,0],[1,0,1,0],[0,0,0,0]],"
            "\"mean_ms_per_image\":2.5}");
}
