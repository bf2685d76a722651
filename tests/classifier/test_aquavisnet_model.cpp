// AquaVisNet without libtorch: preprocessing, the ONNX writer/reader, how
// OpenCV's importer runs the exported graph (against a plain C++ reference
// forward pass), pooling rounding, label smoothing and dataset splits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aie/aquavisnet/dataset.hpp"
#include "aie/aquavisnet/model.hpp"
#include "aie/aquavisnet/onnx_io.hpp"
#include "aie/aquavisnet/smoothing.hpp"
#include "test_images.hpp"

namespace fs = std::filesystem;
using namespace aie::aquavisnet;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("aie_classifier_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Plain reference implementation of Table 1 (floor pooling), for checking
// what OpenCV runs: input CHW floats, returns softmax probabilities.
std::vector<float> reference_forward(const Weights& w, const std::vector<float>& input) {
  auto conv_relu = [](const std::vector<float>& in, int c_in, int side, const WeightTensor& k, const WeightTensor& b) {
    const int c_out = static_cast<int>(k.dims[0]), out_side = side - 2;
    std::vector<float> out(static_cast<size_t>(c_out) * out_side * out_side);
    for (int o = 0; o < c_out; ++o)
      for (int y = 0; y < out_side; ++y)
        for (int x = 0; x < out_side; ++x) {
          float s = b.values[o];
          for (int c = 0; c < c_in; ++c)
            for (int ky = 0; ky < 3; ++ky)
              for (int kx = 0; kx < 3; ++kx)
                s += k.values[((o * c_in + c) * 3 + ky) * 3 + kx] * in[(c * side + y + ky) * side + x + kx];
          out[(o * out_side + y) * out_side + x] = std::max(0.0f, s);
        }
    return out;
  };
  auto pool = [](const std::vector<float>& in, int ch, int side) {
    const int out_side = side / 2;  // floor
    std::vector<float> out(static_cast<size_t>(ch) * out_side * out_side);
    for (int c = 0; c < ch; ++c)
      for (int y = 0; y < out_side; ++y)
        for (int x = 0; x < out_side; ++x) {
          float m = -1e30f;
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx) m = std::max(m, in[(c * side + 2 * y + dy) * side + 2 * x + dx]);
          out[(c * out_side + y) * out_side + x] = m;
        }
    return out;
  };
  auto fc = [](const std::vector<float>& in, const WeightTensor& wt, const WeightTensor& b, bool relu) {
    const int outs = static_cast<int>(wt.dims[0]), ins = static_cast<int>(wt.dims[1]);
    std::vector<float> out(outs);
    for (int o = 0; o < outs; ++o) {
      double s = b.values[o];
      for (int i = 0; i < ins; ++i) s += static_cast<double>(wt.values[static_cast<size_t>(o) * ins + i]) * in[i];
      out[o] = relu ? std::max(0.0f, static_cast<float>(s)) : static_cast<float>(s);
    }
    return out;
  };
  auto x = pool(conv_relu(input, 3, 128, w.conv1_w, w.conv1_b), 32, 126);
  x = pool(conv_relu(x, 32, 63, w.conv2_w, w.conv2_b), 64, 61);
  x = fc(fc(x, w.fc1_w, w.fc1_b, true), w.fc2_w, w.fc2_b, false);
  const float m = *std::max_element(x.begin(), x.end());
  float sum = 0;
  for (auto& v : x) sum += (v = std::exp(v - m));
  for (auto& v : x) v /= sum;
  return x;
}

// Random weights give near-uniform outputs; sharpen the last layer so the
// comparison sees distinct probabilities.
Weights sharp_random_weights(uint32_t seed) {
  Weights w = random_weights(seed);
  for (auto& v : w.fc2_w.values) v *= 40.0f;
  for (auto& v : w.fc1_w.values) v *= 4.0f;
  return w;
}

cv::dnn::Net net_from_bytes(const std::string& bytes) {
  return cv::dnn::readNetFromONNX(bytes.data(), bytes.size());
}

}  // namespace

TEST(AquaVisNetModel, LabelsAreThePapersFourInOutputOrder) {
  ASSERT_EQ(labels().size(), 4u);
  EXPECT_EQ(labels()[0], "normal");
  EXPECT_EQ(labels()[1], "lowlight");
  EXPECT_EQ(labels()[2], "turbid");
  EXPECT_EQ(labels()[3], "lowlight_turbid");
  EXPECT_EQ(label_index("turbid"), 2);
  EXPECT_EQ(label_index("Turbid"), -1);
}

TEST(AquaVisNetModel, Table1GeometryFloorsThePooling) {
  EXPECT_EQ(pooled_size(61, false), 30);
  EXPECT_EQ(pooled_size(61, true), 31);
  EXPECT_EQ(kFlattenSize, 64 * 30 * 30);
}

TEST(AquaVisNetModel, PreprocessingIsAreaResizeRgbOverTwoFiftyFive) {
  // A frame whose left half is pure blue and right half pure red (BGR).
  cv::Mat bgr(480, 640, CV_8UC3, cv::Scalar(255, 0, 0));
  bgr(cv::Rect(320, 0, 320, 480)).setTo(cv::Scalar(0, 0, 255));
  cv::Mat blob;
  preprocess(bgr, blob);
  ASSERT_EQ(blob.dims, 4);
  EXPECT_EQ(blob.size[0], 1);
  EXPECT_EQ(blob.size[1], 3);
  EXPECT_EQ(blob.size[2], 128);
  EXPECT_EQ(blob.size[3], 128);
  const float* p = blob.ptr<float>();
  const int plane = 128 * 128;
  // Channel 0 is red: zero on the left, one on the right; channel 2 is blue.
  EXPECT_FLOAT_EQ(p[0 * plane + 10], 0.0f);
  EXPECT_FLOAT_EQ(p[0 * plane + 120], 1.0f);
  EXPECT_FLOAT_EQ(p[2 * plane + 10], 1.0f);
  EXPECT_FLOAT_EQ(p[2 * plane + 120], 0.0f);
  // Area averaging: red alternating every source column averages to 2/5 or
  // 3/5 over each 5-pixel cell; a bilinear or nearest tap would give 0 or 1.
  cv::Mat stripes(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int x = 0; x < 640; x += 2) stripes.col(x).setTo(cv::Scalar(0, 0, 255));
  preprocess(stripes, blob);
  for (int i = 0; i < plane; i += 97) {
    const float v = blob.ptr<float>()[i];
    EXPECT_TRUE(std::fabs(v - 0.4f) < 0.005f || std::fabs(v - 0.6f) < 0.005f) << "pixel " << i << ": " << v;
  }
  EXPECT_THROW(preprocess(cv::Mat(), blob), std::invalid_argument);
  EXPECT_THROW(preprocess(cv::Mat(10, 10, CV_8UC1), blob), std::invalid_argument);
}

TEST(AquaVisNetModel, AreaResizeIsOpenCvsInterArea) {
  // The preprocessing's own area resize against cv::resize(INTER_AREA): exact
  // for the sizes the project feeds it (camera 640x480, classifier set
  // 320x240, RUIE 400x300), within one grey level elsewhere, and the weights
  // are really area weights (a random image's mean is kept).
  cv::RNG rng(5);
  for (const cv::Size size : {cv::Size(640, 480), cv::Size(320, 240), cv::Size(400, 300), cv::Size(1280, 720),
                              cv::Size(1279, 719), cv::Size(200, 129), cv::Size(256, 256), cv::Size(100, 90)}) {
    for (int kind = 0; kind < 2; ++kind) {
      cv::Mat img(size, CV_8UC3);
      if (kind == 0) rng.fill(img, cv::RNG::UNIFORM, 0, 256);
      else img = aie::test::synthetic_scene(3, size);
      cv::Mat ours, theirs;
      area_resize_bgr8(img, ours, kInputSize, kInputSize);
      cv::resize(img, theirs, cv::Size(kInputSize, kInputSize), 0, 0, cv::INTER_AREA);
      ASSERT_EQ(ours.size(), cv::Size(kInputSize, kInputSize));
      ASSERT_EQ(ours.type(), CV_8UC3);
      double max_diff = 0;
      cv::Mat diff;
      cv::absdiff(ours, theirs, diff);
      cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
      const bool exact = size == cv::Size(640, 480) || size == cv::Size(320, 240) || size == cv::Size(400, 300);
      EXPECT_LE(max_diff, exact ? 0.0 : 1.0) << size << " kind " << kind;
      EXPECT_LE(cv::countNonZero(diff.reshape(1)), exact ? 0 : 49152 / 8) << size << " kind " << kind;
      if (kind == 0 && size.width >= kInputSize && size.height >= kInputSize) {
        EXPECT_NEAR(cv::mean(ours)[0], cv::mean(img)[0], 0.5) << size;
      }
    }
  }
}

TEST(AquaVisNetOnnx, WeightsRoundTripThroughTheFile) {
  const fs::path dir = temp_dir("roundtrip");
  const Weights w = random_weights(7);
  write_onnx(w, (dir / "m.onnx").string());
  const Weights back = read_onnx_weights((dir / "m.onnx").string());
  EXPECT_EQ(back.fc1_w.dims, w.fc1_w.dims);
  EXPECT_EQ(back.fc1_w.values, w.fc1_w.values);
  EXPECT_EQ(back.conv2_w.values, w.conv2_w.values);
  EXPECT_EQ(back.fc2_b.values, w.fc2_b.values);
  fs::remove_all(dir);
}

TEST(AquaVisNetOnnx, WrongShapesAreRefusedByName) {
  Weights w = random_weights(1);
  w.fc1_w.dims = {64, 61 * 61 * 64 / 4};  // what ceil pooling would need
  try {
    onnx_model_bytes(w);
    FAIL() << "wrong fc1 shape accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fc1.weight"), std::string::npos) << e.what();
  }
  Weights nan = random_weights(1);
  nan.conv1_b.values[3] = std::nanf("");
  EXPECT_THROW(onnx_model_bytes(nan), std::invalid_argument);
}

TEST(AquaVisNetOnnx, CorruptFilesAreRefusedWithThePath) {
  const fs::path dir = temp_dir("corrupt");
  const std::string path = (dir / "junk.onnx").string();
  std::ofstream(path) << "this is not protobuf at all \x01\x02\x03";
  try {
    read_onnx_weights(path);
    FAIL() << "junk accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_onnx_weights((dir / "missing.onnx").string()), std::runtime_error);
  // A valid ONNX file that is not Table 1 (one MaxPool node).
  const std::string probe = maxpool_probe_bytes(61, false);
  std::ofstream(dir / "probe.onnx", std::ios::binary).write(probe.data(), static_cast<std::streamsize>(probe.size()));
  EXPECT_THROW(read_onnx_weights((dir / "probe.onnx").string()), std::runtime_error);
  fs::remove_all(dir);
}

// The pitfall: OpenCV's pooling layer rounds up unless told; the
// exported graph pins floor rounding. If the importer ignored ceil_mode = 0,
// the first expectation fails (31 instead of 30).
TEST(AquaVisNetOnnx, OpenCvPoolsSixtyOneToThirtyAsPyTorchDoes) {
  for (const bool ceil_mode : {false, true}) {
    cv::dnn::Net net = net_from_bytes(maxpool_probe_bytes(61, ceil_mode));
    const int shape[] = {1, 1, 61, 61};
    cv::Mat in(4, shape, CV_32F);
    cv::randu(in, 0.0f, 1.0f);
    net.setInput(in);
    const cv::Mat out = net.forward();
    ASSERT_EQ(out.dims, 4);
    EXPECT_EQ(out.size[2], ceil_mode ? 31 : 30) << "ceil_mode=" << ceil_mode;
    EXPECT_EQ(out.size[3], ceil_mode ? 31 : 30) << "ceil_mode=" << ceil_mode;
  }
}

// OpenCV runs the exported graph exactly like the reference Table 1 forward
// pass on a preprocessed image: same layout, flatten order, pooling, softmax.
TEST(AquaVisNetOnnx, OpenCvMatchesTheReferenceForwardPass) {
  const Weights w = sharp_random_weights(3);
  cv::dnn::Net net = net_from_bytes(onnx_model_bytes(w));
  cv::Mat blob;
  preprocess(aie::test::synthetic_scene(5), blob);
  net.setInput(blob);
  const cv::Mat out = net.forward();
  ASSERT_EQ(out.total(), 4u);
  const std::vector<float> input(blob.ptr<float>(), blob.ptr<float>() + kInputValues);
  const std::vector<float> ref = reference_forward(w, input);
  double spread = 0;
  for (int c = 0; c < 4; ++c) {
    EXPECT_NEAR(out.ptr<float>()[c], ref[c], 1e-4) << "class " << c;
    spread = std::max(spread, std::fabs(ref[c] - 0.25));
  }
  EXPECT_GT(spread, 0.05) << "test weights too flat to tell classes apart";
}

TEST(AquaVisNetSmoothing, WindowOneAndNoHysteresisIsTheRawArgmax) {
  LabelSmoother s(1, 0.0);
  s.add({0.7, 0.1, 0.1, 0.1});
  EXPECT_EQ(s.label(), 0);
  s.add({0.1, 0.1, 0.6, 0.2});
  EXPECT_EQ(s.label(), 2);
  EXPECT_DOUBLE_EQ(s.probabilities()[2], 0.6);
}

TEST(AquaVisNetSmoothing, HysteresisHoldsTheLabelThroughAFlicker) {
  LabelSmoother s(3, 0.1);
  for (int i = 0; i < 3; ++i) s.add({0.8, 0.1, 0.05, 0.05});
  EXPECT_EQ(s.label(), 0);
  s.add({0.2, 0.7, 0.05, 0.05});  // one odd frame: mean normal 0.6, lowlight 0.3
  EXPECT_EQ(s.label(), 0);
  s.add({0.2, 0.7, 0.05, 0.05});  // mean normal 0.4, lowlight 0.5: lead 0.1 -> switch
  EXPECT_EQ(s.label(), 1);
  double sum = 0;
  for (double p : s.probabilities()) sum += p;
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_THROW(LabelSmoother(0, 0.0), std::invalid_argument);
  EXPECT_THROW(LabelSmoother(1, 1.5), std::invalid_argument);
}

TEST(AquaVisNetDataset, BalancedSplitIsSeededAndEqualPerClass) {
  const fs::path dir = temp_dir("split");
  const cv::Mat img = aie::test::synthetic_scene(1, {16, 16});
  const int counts[4] = {10, 7, 12, 9};
  for (int c = 0; c < 4; ++c) {
    fs::create_directories(dir / labels()[c]);
    for (int i = 0; i < counts[c]; ++i)
      cv::imwrite((dir / labels()[c] / ("img" + std::to_string(i) + ".png")).string(), img);
  }
  fs::create_directories(dir / "unsorted");
  const LabelledFolder f = scan_labelled_folder(dir.string());
  EXPECT_EQ(f.images.size(), 38u);
  EXPECT_EQ(f.counts[1], 7);
  ASSERT_EQ(f.ignored_dirs.size(), 1u);
  const Split s = balanced_split(f, 0.3, 42);
  EXPECT_EQ(s.per_class_val, 2);  // round(7 * 0.3)
  EXPECT_EQ(s.per_class_train, 5);
  EXPECT_EQ(s.train.size(), 20u);
  EXPECT_EQ(s.val.size(), 8u);
  EXPECT_EQ(s.unused, 38 - 28);
  for (const auto& v : s.val)
    for (const auto& t : s.train) ASSERT_NE(v.path, t.path);
  const Split again = balanced_split(f, 0.3, 42);
  ASSERT_EQ(again.val.size(), s.val.size());
  for (size_t i = 0; i < s.val.size(); ++i) EXPECT_EQ(again.val[i].path, s.val[i].path);
  EXPECT_THROW(scan_labelled_folder((dir / "nope").string()), std::runtime_error);
  EXPECT_THROW(scan_labelled_folder((dir / "unsorted").string()), std::runtime_error);
  fs::remove_all(dir);
}
