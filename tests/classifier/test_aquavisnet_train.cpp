// A tiny libtorch training run: the loss falls, the exported ONNX loads in
// the plugin, and OpenCV's output equals libtorch's on every validation
// image (which catches any preprocessing, layout or pooling mismatch).
#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aie/aquavisnet/onnx_io.hpp"
#include "aie/aquavisnet/train.hpp"
#include "plugin_abi.hpp"
#include "test_images.hpp"

namespace fs = std::filesystem;
using namespace aie::aquavisnet;

namespace {

fs::path make_dataset(int per_class) {
  const fs::path d = fs::temp_directory_path() / ("aie_classifier_train_" + std::to_string(::getpid()));
  fs::remove_all(d);
  for (const auto& label : labels()) {
    fs::create_directories(d / label);
    for (int i = 0; i < per_class; ++i) {
      const cv::Mat scene = aie::test::synthetic_scene(static_cast<uint64_t>(1000 + i), {160, 120});
      cv::imwrite((d / label / ("s" + std::to_string(i) + ".png")).string(), aie::test::degrade(scene, label, i));
    }
  }
  return d;
}

}  // namespace

TEST(AquaVisNetTraining, OneEpochLowersTheLossAndExportsWhatThePluginRuns) {
  const fs::path data = make_dataset(10);
  TrainOptions o;
  o.data_dir = data.string();
  o.out_model = (data / "tiny.onnx").string();
  o.epochs = 1;
  o.batch_size = 4;
  o.learning_rate = 0.005;
  o.val_fraction = 0.3;
  o.seed = 3;
  const TrainReport r = train_classifier(o);
  ASSERT_EQ(r.epochs.size(), 1u);
  EXPECT_EQ(r.split.train.size(), 28u);
  EXPECT_EQ(r.split.val.size(), 12u);
  EXPECT_LT(r.epochs[0].val_loss, r.initial_val_loss);
  EXPECT_GT(r.epochs[0].images_per_second, 0.0);
  EXPECT_EQ(r.val_confusion.total(), 12);

  // OpenCV DNN on the exported file reproduces libtorch's probabilities.
  cv::dnn::Net net = cv::dnn::readNetFromONNX(o.out_model);
  ASSERT_EQ(r.val_probabilities.size(), r.split.val.size());
  cv::Mat blob;
  for (size_t i = 0; i < r.split.val.size(); ++i) {
    preprocess(cv::imread(r.split.val[i].path, cv::IMREAD_COLOR), blob);
    net.setInput(blob);
    const cv::Mat out = net.forward();
    for (int c = 0; c < kNumClasses; ++c)
      ASSERT_NEAR(out.ptr<float>()[c], r.val_probabilities[i][c], 1e-4) << r.split.val[i].path << " class " << c;
  }

  // ... and so does the plugin, loaded as a host would.
  aie::test::AbiInstance inst(aie::test::built_plugin("aquavisnet"),
                              aie::test::params_with({aie::test::text("model", o.out_model)}));
  ASSERT_TRUE(inst.ok()) << inst.created().error;
  EXPECT_EQ(inst.classify(cv::imread(r.split.val[0].path)).probabilities_size(), 4);

  // Fine-tuning starts from the exported weights.
  TrainOptions ft = o;
  ft.init_model = o.out_model;
  ft.out_model = (data / "tuned.onnx").string();
  const TrainReport r2 = train_classifier(ft);
  EXPECT_NEAR(r2.initial_val_loss, r.epochs[0].val_loss, 1e-4);
  EXPECT_EQ(read_onnx_weights(ft.out_model).fc1_w.dims, (std::vector<int64_t>{64, kFlattenSize}));

  // Augmentation and the cosine schedule: seeded (the same run twice gives
  // the same weights), and they change what is learnt; the schedule ends at
  // lr_min_fraction x lr.
  TrainOptions aug = ft;
  aug.augment = true;
  aug.lr_schedule = "cosine";
  aug.out_model = (data / "aug1.onnx").string();
  const TrainReport r3 = train_classifier(aug);
  EXPECT_NEAR(r3.epochs[0].learning_rate, aug.lr_min_fraction * aug.learning_rate, 1e-12);
  EXPECT_DOUBLE_EQ(r2.epochs[0].learning_rate, ft.learning_rate);
  aug.out_model = (data / "aug2.onnx").string();
  train_classifier(aug);
  const Weights a1 = read_onnx_weights((data / "aug1.onnx").string());
  EXPECT_EQ(a1.fc2_w.values, read_onnx_weights((data / "aug2.onnx").string()).fc2_w.values);
  aug.lr_schedule = "constant";
  aug.out_model = (data / "aug3.onnx").string();
  train_classifier(aug);
  const Weights a3 = read_onnx_weights(aug.out_model);
  EXPECT_NE(a1.fc2_w.values, a3.fc2_w.values);
  EXPECT_NE(read_onnx_weights(ft.out_model).fc2_w.values, a3.fc2_w.values);

  fs::remove_all(data);
}

TEST(AquaVisNetTraining, ValDataIsValidatedWholeAndAllOfDataIsTrained) {
  const fs::path data = make_dataset(6);
  const fs::path val = data.string() + "_val";
  fs::remove_all(val);
  for (const auto& label : labels()) {
    fs::create_directories(val / label);
    for (int i = 0; i < 2; ++i) {
      const std::string name = "s" + std::to_string(i) + ".png";
      fs::rename(data / label / name, val / label / name);
    }
  }
  TrainOptions o;
  o.data_dir = data.string();
  o.val_dir = val.string();
  o.out_model = (val / "m.onnx").string();
  o.epochs = 1;
  o.batch_size = 4;
  o.learning_rate = 0.005;
  o.val_fraction = 0.3;  // not used with a validation folder
  o.seed = 3;
  const TrainReport r = train_classifier(o);
  EXPECT_EQ(r.split.train.size(), 16u);
  EXPECT_EQ(r.split.val.size(), 8u);
  EXPECT_EQ(r.val_confusion.total(), 8);
  for (const auto& v : r.split.val) EXPECT_EQ(fs::path(v.path).parent_path().parent_path(), val) << v.path;
  for (const auto& t : r.split.train) EXPECT_EQ(fs::path(t.path).parent_path().parent_path(), data) << t.path;
  fs::remove_all(val);
  fs::remove_all(data);
}

TEST(AquaVisNetTraining, CosineScheduleFallsFromTheLearningRateToItsFloor) {
  TrainOptions o;
  o.learning_rate = 0.002;
  EXPECT_DOUBLE_EQ(scheduled_lr(o, 0, 100), 0.002);
  EXPECT_DOUBLE_EQ(scheduled_lr(o, 99, 100), 0.002);
  o.lr_schedule = "cosine";
  o.lr_min_fraction = 0.1;
  EXPECT_NEAR(scheduled_lr(o, 0, 101), 0.002, 1e-15);
  EXPECT_NEAR(scheduled_lr(o, 50, 101), 0.5 * (0.002 + 0.0002), 1e-15);
  EXPECT_NEAR(scheduled_lr(o, 100, 101), 0.0002, 1e-15);
  double prev = 1;
  for (int s = 0; s < 101; ++s) {
    EXPECT_LT(scheduled_lr(o, s, 101), prev + 1e-18);
    prev = scheduled_lr(o, s, 101);
  }
}

TEST(AquaVisNetTraining, BadInputsAreRefusedClearly) {
  TrainOptions o;
  o.data_dir = "/nonexistent/folder";
  o.out_model = "/tmp/x.onnx";
  try {
    train_classifier(o);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/folder"), std::string::npos) << e.what();
  }
  o.epochs = 0;
  EXPECT_THROW(train_classifier(o), std::invalid_argument);
  o.epochs = 1;
  o.data_dir = "/tmp";
  o.lr_schedule = "step";
  EXPECT_THROW(train_classifier(o), std::invalid_argument);
}
