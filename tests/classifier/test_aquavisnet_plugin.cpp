// The aquavisnet plugin loaded as a host would load it: parameters, model
// search, refusal of wrong or corrupt models, every-Nth-frame and smoothing,
// and the shipped model on images of known class.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "aie/aquavisnet/model.hpp"
#include "aie/aquavisnet/onnx_io.hpp"
#include "plugin.pb.h"
#include "plugin_abi.hpp"
#include "test_images.hpp"
#ifdef AQV_HAVE_SIM
#include "aie/sim/simulate.hpp"
#endif

namespace fs = std::filesystem;
using namespace aie::test;

namespace {

// The built plugin, loaded by the host's loader.
aie::host::PluginLibraryPtr aquavisnet() { return built_plugin("aquavisnet"); }

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("aie_classifier_plugin_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const fs::path kShipped = fs::path(AIE_PLUGIN_DIR) / "models" / "aquavisnet.onnx";

double sum_of(const aie::v1::ClassifierResult& r) {
  double s = 0;
  for (const auto& p : r.probabilities()) s += p.probability();
  return s;
}

}  // namespace

TEST(AquaVisNetPlugin, DescribesItselfAsTheAquavisnetClassifier) {
  const aie_plugin& p = aquavisnet()->table();
  EXPECT_EQ(p.kind, AIE_KIND_CLASSIFIER);
  EXPECT_STREQ(p.name, "aquavisnet");
  aie_blob blob{};
  ASSERT_EQ(p.describe(&blob), AIE_OK);
  aie::v1::PluginDescriptor d;
  ASSERT_TRUE(d.ParseFromArray(blob.data, static_cast<int>(blob.size)));
  std::vector<std::string> names;
  for (const auto& s : d.params()) names.push_back(s.name());
  EXPECT_EQ(names, (std::vector<std::string>{"model", "every_n", "window", "hysteresis"}));
}

TEST(AquaVisNetPlugin, RunsAnExportedModelAndReturnsFourProbabilities) {
  const fs::path dir = temp_dir("run");
  aie::aquavisnet::write_onnx(aie::aquavisnet::random_weights(11), (dir / "m.onnx").string());
  AbiInstance inst(aquavisnet(), params_with({text("model", (dir / "m.onnx").string()), integer("window", 1),
                                            number("hysteresis", 0.0)}));
  ASSERT_TRUE(inst.ok()) << inst.created().error;
  const auto r = inst.classify(synthetic_scene(2, {640, 480}));
  ASSERT_EQ(r.probabilities_size(), 4);
  for (int c = 0; c < 4; ++c) EXPECT_EQ(r.probabilities(c).label(), aie::aquavisnet::labels()[c]);
  EXPECT_NEAR(sum_of(r), 1.0, 1e-5);
  EXPECT_TRUE(r.fresh());
  EXPECT_GE(aie::aquavisnet::label_index(r.label()), 0);
  fs::remove_all(dir);
}

TEST(AquaVisNetPlugin, RefusesMissingCorruptAndWrongModelsWithTheReason) {
  const fs::path dir = temp_dir("refuse");
  {
    AbiInstance missing(aquavisnet(), params_with({text("model", (dir / "none.onnx").string())}));
    EXPECT_FALSE(missing.ok());
    EXPECT_EQ(missing.created().status, AIE_ERR_OUT_OF_RANGE);
    EXPECT_NE(missing.created().error.find("none.onnx"), std::string::npos) << missing.created().error;
  }
  {
    std::ofstream(dir / "junk.onnx") << "not a model";
    AbiInstance junk(aquavisnet(), params_with({text("model", (dir / "junk.onnx").string())}));
    EXPECT_FALSE(junk.ok());
    EXPECT_NE(junk.created().error.find("not a readable ONNX model"), std::string::npos) << junk.created().error;
  }
  {
    // Truncated: the first half of a real export.
    const std::string bytes = aie::aquavisnet::onnx_model_bytes(aie::aquavisnet::random_weights(2));
    std::ofstream(dir / "cut.onnx", std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
    AbiInstance cut(aquavisnet(), params_with({text("model", (dir / "cut.onnx").string())}));
    EXPECT_FALSE(cut.ok());
    EXPECT_FALSE(cut.created().error.empty());
  }
  {
    // A valid ONNX graph that is not AquaVisNet: wrong input and output.
    const std::string probe = aie::aquavisnet::maxpool_probe_bytes(61, false);
    std::ofstream(dir / "pool.onnx", std::ios::binary).write(probe.data(), static_cast<std::streamsize>(probe.size()));
    AbiInstance pool(aquavisnet(), params_with({text("model", (dir / "pool.onnx").string())}));
    EXPECT_FALSE(pool.ok());
    EXPECT_NE(pool.created().error.find("pool.onnx"), std::string::npos) << pool.created().error;
  }
  {
    AbiInstance bad_n(aquavisnet(), params_with({text("model", (dir / "none.onnx").string()), integer("every_n", 0)}));
    EXPECT_EQ(bad_n.created().status, AIE_ERR_OUT_OF_RANGE);
    EXPECT_NE(bad_n.created().error.find("every_n"), std::string::npos) << bad_n.created().error;
  }
  fs::remove_all(dir);
}

// The loader holds a model to Table 1's shape before OpenCV's importer reads
// it (plugins/aquavisnet/src/onnx_check.hpp): OpenCV 4.6 crashes on some valid
// Protobuf. Each refusal names the file and what is wrong.
TEST(AquaVisNetPlugin, RefusesModelsNotShapedLikeTable1BeforeOpenCvReadsThem) {
  const fs::path fixtures = fs::path(AIE_SOURCE_DIR) / "tests" / "fixtures" / "onnx";
  const auto refusal = [&](const std::string& file) {
    AbiInstance inst(aquavisnet(), params_with({text("model", (fixtures / file).string())}));
    EXPECT_FALSE(inst.ok()) << file;
    EXPECT_EQ(inst.created().status, AIE_ERR_OUT_OF_RANGE) << file;
    EXPECT_NE(inst.created().error.find(file), std::string::npos) << inst.created().error;
    return inst.created().error;
  };
  // What OpenCV 4.6 crashed on (found by fuzz_onnx_model): the first Conv's
  // weights and bias are named by no initializer.
  EXPECT_NE(refusal("tiny_conv_weights_given_by_nothing.onnx")
                .find("is not an AquaVisNet ONNX model: node 0 (Conv 'conv1') takes input 1 'conv1.weight' that is no "
                      "initializer"),
            std::string::npos);
  EXPECT_NE(refusal("tiny_one_channel_input.onnx").find("has 1 in dimension 1; AquaVisNet takes [N,3,128,128]"),
            std::string::npos);
  EXPECT_NE(refusal("not_onnx.onnx").find("is not a readable ONNX model"), std::string::npos);
  // Passes the shape check, runs, but gives no probabilities.
  EXPECT_NE(refusal("tiny_no_softmax.onnx").find("missing Softmax"), std::string::npos);
}

// The shape check lets through what torch.onnx may write for the same
// network (float_data, initializers listed as inputs, a symbolic batch,
// Gemm's alpha and beta): both files give the same probabilities.
TEST(AquaVisNetPlugin, LoadsSmallModelsOfTable1sOperatorsWrittenEitherWay) {
  const fs::path fixtures = fs::path(AIE_SOURCE_DIR) / "tests" / "fixtures" / "onnx";
  std::vector<std::vector<float>> probabilities;
  for (const char* file : {"tiny_aquavisnet.onnx", "tiny_aquavisnet_torch_style.onnx"}) {
    AbiInstance inst(aquavisnet(), params_with({text("model", (fixtures / file).string()), integer("window", 1)}));
    ASSERT_TRUE(inst.ok()) << inst.created().error;
    const auto r = inst.classify(synthetic_scene(3));
    EXPECT_NEAR(sum_of(r), 1.0, 1e-5);
    probabilities.emplace_back();
    for (const auto& p : r.probabilities()) probabilities.back().push_back(p.probability());
  }
  EXPECT_EQ(probabilities[0], probabilities[1]);
}

TEST(AquaVisNetPlugin, EveryNthFrameRunsTheNetworkAndHoldsTheLabelBetween) {
  const fs::path dir = temp_dir("every_n");
  aie::aquavisnet::write_onnx(aie::aquavisnet::random_weights(5), (dir / "m.onnx").string());
  AbiInstance inst(aquavisnet(), params_with({text("model", (dir / "m.onnx").string()), integer("every_n", 3)}));
  ASSERT_TRUE(inst.ok()) << inst.created().error;
  std::vector<bool> fresh;
  for (int i = 0; i < 7; ++i) fresh.push_back(inst.classify(synthetic_scene(static_cast<uint64_t>(i))).fresh());
  EXPECT_EQ(fresh, (std::vector<bool>{true, false, false, true, false, false, true}));
  fs::remove_all(dir);
}

TEST(AquaVisNetPlugin, RefusesImagesThatAreNotBgr) {
  const fs::path dir = temp_dir("gray");
  aie::aquavisnet::write_onnx(aie::aquavisnet::random_weights(5), (dir / "m.onnx").string());
  AbiInstance inst(aquavisnet(), params_with({text("model", (dir / "m.onnx").string())}));
  ASSERT_TRUE(inst.ok());
  EXPECT_THROW(inst.classify(cv::Mat(48, 64, CV_8UC1, cv::Scalar(3))), std::runtime_error);
  fs::remove_all(dir);
}

// The shipped model, found with no configuration, on simulator frames of
// known class rendered with another seed than the training set's (seed 1).
TEST(AquaVisNetShippedModel, IsFoundNextToThePluginAndLabelsKnownImages) {
  ASSERT_TRUE(fs::exists(kShipped)) << kShipped << " missing: the build copies plugins/aquavisnet/models/aquavisnet.onnx";
  AbiInstance inst(aquavisnet(), params_with({integer("window", 1), number("hysteresis", 0.0), integer("every_n", 1)}));
  ASSERT_TRUE(inst.ok()) << inst.created().error;
#ifndef AQV_HAVE_SIM
  GTEST_SKIP() << "the simulator (aie_sim) is not built";
#else
  const fs::path dir = temp_dir("sim");
  aie::sim::SimulateOptions o;
  o.out_dir = dir.string();
  o.seed = 7;
  // The camera's 640x480, which the shipped model is fine-tuned for (it is
  // weaker on 320x240 frames, whose sensor noise survives the resize more:
  // README).
  o.scale = 1.0;
  aie::sim::simulate_classifier_set(o, 3);
  int correct = 0, total = 0;
  std::string wrong;
  for (const auto& label : aie::aquavisnet::labels())
    for (const auto& e : fs::directory_iterator(dir / label)) {
      const auto r = inst.classify(cv::imread(e.path().string(), cv::IMREAD_COLOR));
      EXPECT_NEAR(sum_of(r), 1.0, 1e-5);
      if (r.label() == label) ++correct;
      else wrong += " " + e.path().string() + " -> " + r.label();
      ++total;
    }
  EXPECT_EQ(total, 12);
  EXPECT_GE(correct, total - 1) << "wrong:" << wrong;
  fs::remove_all(dir);
#endif
}
