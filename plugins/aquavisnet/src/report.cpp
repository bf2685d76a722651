// Reports of a training run: JSON and the training-curve PNG (drawn with
// OpenCV, no plotting library). No libtorch here.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/aquavisnet/train.hpp"

namespace aie::aquavisnet {
namespace {

std::string json_string(const std::string& s) {
  std::ostringstream o;
  o << '"';
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') o << '\\' << c;
    else if (c < 0x20) o << "\\u" << std::hex << std::setw(4) << std::setfill('0') << static_cast<int>(c) << std::dec;
    else o << c;
  }
  o << '"';
  return o.str();
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream o;
  o << std::setprecision(8) << v;
  return o.str();
}

std::string confusion_json(const Confusion& c) {
  std::ostringstream o;
  o << "{\"labels\": [";
  for (int i = 0; i < kNumClasses; ++i) o << (i ? ", " : "") << json_string(labels()[i]);
  o << "], \"rows_true_columns_predicted\": [";
  for (int i = 0; i < kNumClasses; ++i) {
    o << (i ? ", " : "") << '[';
    for (int j = 0; j < kNumClasses; ++j) o << (j ? ", " : "") << c.counts[i][j];
    o << ']';
  }
  o << "], \"accuracy\": " << json_number(c.accuracy()) << ", \"total\": " << c.total() << '}';
  return o.str();
}

}  // namespace

std::string confusion_text(const Confusion& c) {
  std::ostringstream o;
  o << std::left << std::setw(18) << "true \\ predicted";
  for (const auto& l : labels()) o << std::right << std::setw(16) << l;
  o << '\n';
  for (int i = 0; i < kNumClasses; ++i) {
    o << std::left << std::setw(18) << labels()[i];
    for (int j = 0; j < kNumClasses; ++j) o << std::right << std::setw(16) << c.counts[i][j];
    o << '\n';
  }
  return o.str();
}

void write_train_report_json(const TrainReport& r, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot open '" + path + "' for writing");
  const auto& op = r.options;
  f << "{\n  \"model\": " << json_string(op.out_model) << ",\n";
  f << "  \"data\": " << json_string(op.data_dir) << ",\n";
  f << "  \"init\": " << (op.init_model.empty() ? "null" : json_string(op.init_model)) << ",\n";
  f << "  \"val_data\": " << (op.val_dir.empty() ? "null" : json_string(op.val_dir)) << ",\n";
  f << "  \"options\": {\"epochs\": " << op.epochs << ", \"batch_size\": " << op.batch_size
    << ", \"learning_rate\": " << json_number(op.learning_rate) << ", \"momentum\": " << json_number(op.momentum)
    << ", \"optimizer\": " << json_string(op.optimizer) << ", \"loss\": \"cross_entropy\", \"val_fraction\": " << json_number(op.val_fraction)
    << ", \"max_per_class\": " << op.max_per_class << ", \"seed\": " << op.seed << ", \"threads\": " << op.threads
    << ", \"lr_schedule\": " << json_string(op.lr_schedule) << ", \"lr_min_fraction\": " << json_number(op.lr_min_fraction)
    << ", \"augment\": " << (op.augment ? "true" : "false") << "},\n";
  f << "  \"preprocessing\": \"resize to 128x128 with INTER_AREA, BGR->RGB, scale 1/255, NCHW\",\n";
  f << "  \"split\": {\"train_images\": " << r.split.train.size() << ", \"val_images\": " << r.split.val.size()
    << ", \"per_class_train\": " << r.split.per_class_train << ", \"per_class_val\": " << r.split.per_class_val
    << ", \"unused_images\": " << r.split.unused << ", \"missing_classes\": [";
  for (size_t i = 0; i < r.split.missing_classes.size(); ++i)
    f << (i ? ", " : "") << json_string(r.split.missing_classes[i]);
  f << "]},\n";
  f << "  \"initial\": {\"val_loss\": " << json_number(r.initial_val_loss)
    << ", \"val_accuracy\": " << json_number(r.initial_val_accuracy) << "},\n";
  f << "  \"epochs\": [\n";
  for (size_t i = 0; i < r.epochs.size(); ++i) {
    const auto& e = r.epochs[i];
    f << "    {\"epoch\": " << e.epoch << ", \"train_loss\": " << json_number(e.train_loss)
      << ", \"train_accuracy\": " << json_number(e.train_accuracy) << ", \"val_loss\": " << json_number(e.val_loss)
      << ", \"val_accuracy\": " << json_number(e.val_accuracy) << ", \"seconds\": " << json_number(e.seconds)
      << ", \"images_per_second\": " << json_number(e.images_per_second)
      << ", \"learning_rate\": " << json_number(e.learning_rate) << '}'
      << (i + 1 < r.epochs.size() ? "," : "") << '\n';
  }
  f << "  ],\n";
  f << "  \"final\": {\"train_accuracy\": " << json_number(r.train_confusion.accuracy())
    << ", \"val_accuracy\": " << json_number(r.val_confusion.accuracy()) << "},\n";
  f << "  \"val_confusion\": " << confusion_json(r.val_confusion) << ",\n";
  f << "  \"train_confusion\": " << confusion_json(r.train_confusion) << ",\n";
  f << "  \"total_seconds\": " << json_number(r.total_seconds) << "\n}\n";
  if (!f) throw std::runtime_error("failed writing '" + path + "'");
}

void write_train_curve_png(const TrainReport& r, const std::string& path) {
  // Two panels side by side: loss (left), accuracy (right); x = epoch 0..N
  // (0 is the untrained validation point).
  const int panel_w = 480, panel_h = 360, margin = 50;
  cv::Mat img(panel_h, 2 * panel_w, CV_8UC3, cv::Scalar(255, 255, 255));
  const int n = static_cast<int>(r.epochs.size());
  double max_loss = r.initial_val_loss;
  for (const auto& e : r.epochs) max_loss = std::max({max_loss, e.train_loss, e.val_loss});
  if (!(max_loss > 0.0) || !std::isfinite(max_loss)) max_loss = 1.0;
  const cv::Scalar train_colour(200, 80, 0), val_colour(0, 110, 230), axis(60, 60, 60);
  auto draw_panel = [&](int x0, const std::string& title, double ymax, auto value_of_train, auto value_of_val,
                        double initial_val) {
    const cv::Point origin(x0 + margin, panel_h - margin);
    const int w = panel_w - 2 * margin, h = panel_h - 2 * margin;
    cv::line(img, origin, origin + cv::Point(w, 0), axis, 1);
    cv::line(img, origin, origin - cv::Point(0, h), axis, 1);
    cv::putText(img, title, cv::Point(x0 + margin, margin - 20), cv::FONT_HERSHEY_SIMPLEX, 0.6, axis, 1, cv::LINE_AA);
    std::ostringstream ym;
    ym << std::setprecision(3) << ymax;
    cv::putText(img, ym.str(), cv::Point(x0 + 4, origin.y - h + 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, axis, 1, cv::LINE_AA);
    cv::putText(img, "0", cv::Point(x0 + 30, origin.y + 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, axis, 1, cv::LINE_AA);
    cv::putText(img, "epoch", cv::Point(origin.x + w - 40, origin.y + 30), cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1, cv::LINE_AA);
    auto pt = [&](int epoch, double v) {
      const double fx = n > 0 ? static_cast<double>(epoch) / n : 0.0;
      const double fy = std::clamp(v / ymax, 0.0, 1.0);
      return cv::Point(origin.x + static_cast<int>(fx * w), origin.y - static_cast<int>(fy * h));
    };
    for (int i = 0; i <= n; ++i) {
      const cv::Point t = pt(i, 0);
      cv::line(img, t, t + cv::Point(0, 4), axis, 1);
      cv::putText(img, std::to_string(i), t + cv::Point(-4, 18), cv::FONT_HERSHEY_SIMPLEX, 0.35, axis, 1, cv::LINE_AA);
    }
    cv::Point prev_val = pt(0, initial_val);
    cv::circle(img, prev_val, 3, val_colour, cv::FILLED, cv::LINE_AA);
    for (int i = 0; i < n; ++i) {
      const cv::Point tv = pt(i + 1, value_of_train(r.epochs[i]));
      const cv::Point vv = pt(i + 1, value_of_val(r.epochs[i]));
      if (i > 0) cv::line(img, pt(i, value_of_train(r.epochs[i - 1])), tv, train_colour, 2, cv::LINE_AA);
      cv::line(img, prev_val, vv, val_colour, 2, cv::LINE_AA);
      cv::circle(img, tv, 3, train_colour, cv::FILLED, cv::LINE_AA);
      cv::circle(img, vv, 3, val_colour, cv::FILLED, cv::LINE_AA);
      prev_val = vv;
    }
    cv::putText(img, "training", cv::Point(origin.x + w - 150, margin - 2), cv::FONT_HERSHEY_SIMPLEX, 0.45, train_colour, 1, cv::LINE_AA);
    cv::putText(img, "validation", cv::Point(origin.x + w - 70, margin - 2), cv::FONT_HERSHEY_SIMPLEX, 0.45, val_colour, 1, cv::LINE_AA);
  };
  draw_panel(0, "cross-entropy loss", max_loss, [](const EpochStats& e) { return e.train_loss; },
             [](const EpochStats& e) { return e.val_loss; }, r.initial_val_loss);
  draw_panel(panel_w, "accuracy", 1.0, [](const EpochStats& e) { return e.train_accuracy; },
             [](const EpochStats& e) { return e.val_accuracy; }, r.initial_val_accuracy);
  if (!cv::imwrite(path, img)) throw std::runtime_error("cannot write training curve '" + path + "'");
}

}  // namespace aie::aquavisnet
