// The only translation unit that includes libtorch. Trains the Table 1
// network on a labelled folder and exports it through onnx_io (the ONNX
// writer does not depend on libtorch).
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "aie/aquavisnet/onnx_io.hpp"
#include "aie/aquavisnet/train.hpp"

namespace aie::aquavisnet {
namespace {

struct AquaVisNetImpl : torch::nn::Module {
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};

  AquaVisNetImpl() {
    conv1 = register_module("conv1", torch::nn::Conv2d(torch::nn::Conv2dOptions(kInputChannels, kConv1Filters, 3)));
    conv2 = register_module("conv2", torch::nn::Conv2d(torch::nn::Conv2dOptions(kConv1Filters, kConv2Filters, 3)));
    fc1 = register_module("fc1", torch::nn::Linear(kFlattenSize, kFc1Units));
    fc2 = register_module("fc2", torch::nn::Linear(kFc1Units, kNumClasses));
  }

  // Logits; the softmax is part of the exported graph, and cross_entropy
  // applies log-softmax itself.
  torch::Tensor forward(torch::Tensor x) {
    x = torch::max_pool2d(torch::relu(conv1->forward(x)), 2, 2);  // floors: 126 -> 63
    x = torch::max_pool2d(torch::relu(conv2->forward(x)), 2, 2);  // floors: 61 -> 30
    x = torch::relu(fc1->forward(x.flatten(1)));
    return fc2->forward(x);
  }
};
TORCH_MODULE(AquaVisNet);

WeightTensor to_weight(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  WeightTensor w;
  for (auto d : c.sizes()) w.dims.push_back(d);
  w.values.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  return w;
}

Weights export_weights(AquaVisNet& net) {
  return {to_weight(net->conv1->weight), to_weight(net->conv1->bias), to_weight(net->conv2->weight),
          to_weight(net->conv2->bias),   to_weight(net->fc1->weight),   to_weight(net->fc1->bias),
          to_weight(net->fc2->weight),   to_weight(net->fc2->bias)};
}

void load_weights(AquaVisNet& net, const Weights& w) {
  torch::NoGradGuard no_grad;
  auto set = [](torch::Tensor& param, const WeightTensor& src) {
    const torch::Tensor t =
        torch::from_blob(const_cast<float*>(src.values.data()), src.dims, torch::kFloat32).clone();
    param.copy_(t);
  };
  set(net->conv1->weight, w.conv1_w);
  set(net->conv1->bias, w.conv1_b);
  set(net->conv2->weight, w.conv2_w);
  set(net->conv2->bias, w.conv2_b);
  set(net->fc1->weight, w.fc1_w);
  set(net->fc1->bias, w.fc1_b);
  set(net->fc2->weight, w.fc2_w);
  set(net->fc2->bias, w.fc2_b);
}

// Images already through step 1 of the preprocessing (128x128 BGR8).
struct Loaded {
  std::vector<cv::Mat> images;
  std::vector<int64_t> labels;
};

Loaded load_images(const std::vector<LabelledImage>& list) {
  Loaded out;
  out.images.reserve(list.size());
  for (const auto& im : list) {
    const cv::Mat bgr = cv::imread(im.path, cv::IMREAD_COLOR);
    if (bgr.empty()) throw std::runtime_error("cannot read image '" + im.path + "'");
    out.images.push_back(resize_for_network(bgr).clone());
    out.labels.push_back(im.label);
  }
  return out;
}

// Steps 2-4 of the preprocessing for a batch, into an NCHW float tensor.
// With `augment` (training batches only), each image is flipped left-right
// with p = 0.5 and its [0, 1] values scaled by a brightness gain in
// [0.9, 1.1] times a per-channel gain in [0.95, 1.05], clamped to [0, 1].
std::pair<torch::Tensor, torch::Tensor> make_batch(const Loaded& data, const std::vector<size_t>& order, size_t begin,
                                                   size_t end, std::mt19937_64* augment = nullptr) {
  const auto n = static_cast<int64_t>(end - begin);
  torch::Tensor x = torch::empty({n, kInputChannels, kInputSize, kInputSize}, torch::kFloat32);
  torch::Tensor y = torch::empty({n}, torch::kInt64);
  float* px = x.data_ptr<float>();
  int64_t* py = y.data_ptr<int64_t>();
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  cv::Mat flipped;
  for (int64_t i = 0; i < n; ++i) {
    const size_t k = order[begin + static_cast<size_t>(i)];
    float* chw = px + i * kInputValues;
    if (!augment) {
      to_input_chw(data.images[k], chw);
    } else {
      std::mt19937_64& rng = *augment;
      const bool flip = unit(rng) < 0.5f;
      const float brightness = 0.9f + 0.2f * unit(rng);
      float gain[kInputChannels];
      for (float& g : gain) g = brightness * (0.95f + 0.1f * unit(rng));
      if (flip) cv::flip(data.images[k], flipped, 1);
      to_input_chw(flip ? flipped : data.images[k], chw);
      constexpr int plane = kInputSize * kInputSize;
      for (int c = 0; c < kInputChannels; ++c)
        for (int j = 0; j < plane; ++j) chw[c * plane + j] = std::min(1.0f, chw[c * plane + j] * gain[c]);
    }
    py[i] = data.labels[k];
  }
  return {x, y};
}

struct Evaluation {
  double loss = 0;
  Confusion confusion;
  std::vector<Probabilities> probabilities;
};

Evaluation evaluate(AquaVisNet& net, const Loaded& data) {
  torch::NoGradGuard no_grad;
  net->eval();
  Evaluation ev;
  std::vector<size_t> order(data.images.size());
  std::iota(order.begin(), order.end(), size_t{0});
  double loss_sum = 0;
  constexpr size_t kEvalBatch = 64;
  for (size_t b = 0; b < order.size(); b += kEvalBatch) {
    const size_t e = std::min(order.size(), b + kEvalBatch);
    auto [x, y] = make_batch(data, order, b, e);
    const torch::Tensor logits = net->forward(x);
    loss_sum += torch::nn::functional::cross_entropy(logits, y).item<double>() * static_cast<double>(e - b);
    const torch::Tensor pred = logits.argmax(1);
    const torch::Tensor prob = torch::softmax(logits, 1).to(torch::kFloat64).contiguous();
    const double* pp = prob.data_ptr<double>();
    for (size_t i = 0; i < e - b; ++i) {
      Probabilities p{};
      for (int c = 0; c < kNumClasses; ++c) p[c] = pp[i * kNumClasses + c];
      ev.probabilities.push_back(p);
    }
    for (size_t i = 0; i < e - b; ++i)
      ev.confusion.add(static_cast<int>(y[static_cast<int64_t>(i)].item<int64_t>()),
                       static_cast<int>(pred[static_cast<int64_t>(i)].item<int64_t>()));
  }
  ev.loss = order.empty() ? 0.0 : loss_sum / static_cast<double>(order.size());
  net->train();
  return ev;
}

void check_options(const TrainOptions& o) {
  if (o.data_dir.empty()) throw std::invalid_argument("no data folder given");
  if (o.out_model.empty()) throw std::invalid_argument("no output model path given");
  if (o.epochs < 1) throw std::invalid_argument("epochs must be >= 1");
  if (o.batch_size < 1) throw std::invalid_argument("batch size must be >= 1");
  if (!(o.learning_rate > 0.0 && std::isfinite(o.learning_rate))) throw std::invalid_argument("learning rate must be > 0");
  if (!(o.momentum >= 0.0 && o.momentum < 1.0)) throw std::invalid_argument("momentum must be in [0, 1)");
  if (o.threads < 1) throw std::invalid_argument("threads must be >= 1");
  if (o.optimizer != "sgd" && o.optimizer != "adam")
    throw std::invalid_argument("optimizer must be sgd or adam, got '" + o.optimizer + "'");
  if (o.lr_schedule != "constant" && o.lr_schedule != "cosine")
    throw std::invalid_argument("learning-rate schedule must be constant or cosine, got '" + o.lr_schedule + "'");
  if (!(o.lr_min_fraction >= 0.0 && o.lr_min_fraction <= 1.0))
    throw std::invalid_argument("the minimum learning-rate fraction must be in [0, 1]");
}

}  // namespace

double scheduled_lr(const TrainOptions& o, int64_t step, int64_t total_steps) {
  if (o.lr_schedule != "cosine" || total_steps <= 1) return o.learning_rate;
  const double f = static_cast<double>(std::clamp<int64_t>(step, 0, total_steps - 1)) /
                   static_cast<double>(total_steps - 1);
  const double lo = o.lr_min_fraction * o.learning_rate;
  return lo + 0.5 * (o.learning_rate - lo) * (1.0 + std::cos(3.14159265358979323846 * f));
}

TrainReport train_classifier(const TrainOptions& options, const ProgressFn& on_step, const EpochFn& on_epoch) {
  check_options(options);
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  TrainReport report;
  report.options = options;
  if (options.val_dir.empty()) {
    report.split = balanced_split(scan_labelled_folder(options.data_dir), options.val_fraction, options.seed,
                                  options.max_per_class);
  } else {
    report.split = balanced_split(scan_labelled_folder(options.data_dir), 0.0, options.seed, options.max_per_class);
    Split v = balanced_split(scan_labelled_folder(options.val_dir), 0.0, options.seed, 0);
    report.split.val = std::move(v.train);
    report.split.per_class_val = v.per_class_train;
  }
  const Loaded train = load_images(report.split.train);
  const Loaded val = load_images(report.split.val);

  torch::set_num_threads(options.threads);
  torch::manual_seed(options.seed);
  AquaVisNet net;
  if (!options.init_model.empty()) load_weights(net, read_onnx_weights(options.init_model));
  std::unique_ptr<torch::optim::Optimizer> opt;
  if (options.optimizer == "sgd")
    opt = std::make_unique<torch::optim::SGD>(
        net->parameters(), torch::optim::SGDOptions(options.learning_rate).momentum(options.momentum));
  else
    opt = std::make_unique<torch::optim::Adam>(net->parameters(), torch::optim::AdamOptions(options.learning_rate));

  if (!val.images.empty()) {
    const Evaluation ev0 = evaluate(net, val);
    report.initial_val_loss = ev0.loss;
    report.initial_val_accuracy = ev0.confusion.accuracy();
  }

  std::mt19937_64 rng(options.seed);
  std::mt19937_64 augment_rng(options.seed ^ 0x9e3779b97f4a7c15ULL);
  std::vector<size_t> order(train.images.size());
  std::iota(order.begin(), order.end(), size_t{0});
  const auto batch = static_cast<size_t>(options.batch_size);
  const int64_t steps = static_cast<int64_t>((order.size() + batch - 1) / batch);
  double images_done = 0, train_seconds = 0;
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    std::shuffle(order.begin(), order.end(), rng);
    const auto t_epoch = clock::now();
    double loss_sum = 0;
    int64_t correct = 0, seen = 0;
    for (int64_t step = 0; step < steps; ++step) {
      const size_t b = static_cast<size_t>(step) * batch, e = std::min(order.size(), b + batch);
      auto [x, y] = make_batch(train, order, b, e, options.augment ? &augment_rng : nullptr);
      const double lr = scheduled_lr(options, static_cast<int64_t>(epoch - 1) * steps + step, steps * options.epochs);
      for (auto& group : opt->param_groups()) group.options().set_lr(lr);
      opt->zero_grad();
      const torch::Tensor logits = net->forward(x);
      const torch::Tensor loss = torch::nn::functional::cross_entropy(logits, y);
      loss.backward();
      opt->step();
      const double l = loss.item<double>();
      if (!std::isfinite(l))
        throw std::runtime_error("training diverged (loss is not finite) at epoch " + std::to_string(epoch) +
                                 "; lower the learning rate");
      loss_sum += l * static_cast<double>(e - b);
      correct += logits.argmax(1).eq(y).sum().item<int64_t>();
      seen += static_cast<int64_t>(e - b);
      if (on_step) {
        const double secs = train_seconds + std::chrono::duration<double>(clock::now() - t_epoch).count();
        const double done = images_done + static_cast<double>(seen);
        TrainProgress p;
        p.epoch = epoch;
        p.epochs = options.epochs;
        p.step = step + 1;
        p.steps = steps;
        p.running_loss = loss_sum / static_cast<double>(seen);
        p.running_accuracy = static_cast<double>(correct) / static_cast<double>(seen);
        p.images_per_second = secs > 0 ? done / secs : 0.0;
        const double total = static_cast<double>(order.size()) * options.epochs;
        p.eta_seconds = p.images_per_second > 0 ? (total - done) / p.images_per_second : 0.0;
        on_step(p);
      }
    }
    const double secs = std::chrono::duration<double>(clock::now() - t_epoch).count();
    train_seconds += secs;
    images_done += static_cast<double>(seen);
    EpochStats st;
    st.epoch = epoch;
    st.train_loss = loss_sum / static_cast<double>(std::max<int64_t>(seen, 1));
    st.train_accuracy = static_cast<double>(correct) / static_cast<double>(std::max<int64_t>(seen, 1));
    st.seconds = secs;
    st.images_per_second = secs > 0 ? static_cast<double>(seen) / secs : 0.0;
    st.learning_rate = scheduled_lr(options, static_cast<int64_t>(epoch) * steps - 1, steps * options.epochs);
    if (!val.images.empty()) {
      const Evaluation ev = evaluate(net, val);
      st.val_loss = ev.loss;
      st.val_accuracy = ev.confusion.accuracy();
      if (epoch == options.epochs) {
        report.val_confusion = ev.confusion;
        report.val_probabilities = ev.probabilities;
      }
    }
    report.epochs.push_back(st);
    if (on_epoch) on_epoch(st);
  }
  report.train_confusion = evaluate(net, train).confusion;

  ExportInfo info;
  info.doc = "AquaVisNet (Table 1) trained by aie train-classifier on " + options.data_dir;
  info.metadata["train_images"] = std::to_string(report.split.train.size());
  info.metadata["val_images"] = std::to_string(report.split.val.size());
  info.metadata["val_accuracy"] = std::to_string(report.val_confusion.accuracy());
  info.metadata["epochs"] = std::to_string(options.epochs);
  info.metadata["seed"] = std::to_string(options.seed);
  info.metadata["lr_schedule"] = options.lr_schedule;
  info.metadata["augment"] = options.augment ? "hflip, brightness 0.9-1.1, channel gain 0.95-1.05" : "none";
  write_onnx(export_weights(net), options.out_model, info);
  report.total_seconds = std::chrono::duration<double>(clock::now() - t_start).count();
  return report;
}

}  // namespace aie::aquavisnet
