// Training AquaVisNet (paper, Section 3.2): cross-entropy, SGD, learning
// rate 0.001, batch 32, 10 epochs by default, seeded. This header does not
// include libtorch: only src/train.cpp does (it compiles slowly).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "aie/aquavisnet/dataset.hpp"
#include "aie/aquavisnet/model.hpp"

namespace aie::aquavisnet {

struct TrainOptions {
  std::string data_dir;            // class subfolders
  std::string out_model;           // ONNX to write
  std::string init_model;          // optional ONNX to start from (fine-tuning)
  // Optional folder of class subfolders to validate on (all of it, balanced):
  // then all of data_dir is trained on and val_fraction is not used.
  std::string val_dir;
  int epochs = 10;
  int batch_size = 32;
  double learning_rate = 0.001;
  std::string optimizer = "sgd";   // "sgd" (the paper's) or "adam"
  double momentum = 0.9;           // SGD only; 0 gives plain SGD
  double val_fraction = 0.3;       // the paper: 1712 of 5712 images
  int64_t max_per_class = 0;       // 0 = as many as the smallest class has
  uint64_t seed = 42;
  int threads = 2;                 // libtorch intra-op threads
  // Learning rate over the run: "constant" (the paper's), or "cosine": from
  // learning_rate down to lr_min_fraction x learning_rate along a half cosine,
  // updated every batch.
  std::string lr_schedule = "constant";
  double lr_min_fraction = 0.01;
  // Light augmentation of the training images only (seeded): horizontal flip
  // (p = 0.5), brightness gain in [0.9, 1.1] and a per-channel colour gain in
  // [0.95, 1.05], on the [0, 1] input. Small enough not to cross the class
  // definitions (a light frame stays brighter than any dark one).
  bool augment = false;
};

// Learning rate at `step` of `total_steps` (0-based) under options' schedule.
double scheduled_lr(const TrainOptions& options, int64_t step, int64_t total_steps);

struct EpochStats {
  int epoch = 0;                   // 1-based
  double train_loss = 0, train_accuracy = 0;
  double val_loss = 0, val_accuracy = 0;
  double seconds = 0;
  double images_per_second = 0;    // training throughput (forward + backward)
  double learning_rate = 0;        // at the epoch's last batch
};

struct TrainReport {
  TrainOptions options;
  Split split;
  std::vector<EpochStats> epochs;
  Confusion val_confusion;         // after the last epoch
  Confusion train_confusion;       // after the last epoch, evaluated without updates
  // Softmax outputs of libtorch for each validation image (split.val order)
  // after the last epoch: lets a test prove the exported ONNX computes the same.
  std::vector<Probabilities> val_probabilities;
  double initial_val_loss = 0;     // before the first update
  double initial_val_accuracy = 0;
  double total_seconds = 0;
};

struct TrainProgress {
  int epoch = 0, epochs = 0;
  int64_t step = 0, steps = 0;     // batches within the epoch
  double running_loss = 0, running_accuracy = 0;
  double images_per_second = 0;
  double eta_seconds = 0;          // for the whole run
};
using ProgressFn = std::function<void(const TrainProgress&)>;
using EpochFn = std::function<void(const EpochStats&)>;

// Loads the images, trains, exports the ONNX model. Throws with a clear
// message on bad input (missing folder, unreadable image, wrong --init).
TrainReport train_classifier(const TrainOptions& options, const ProgressFn& on_step = {},
                             const EpochFn& on_epoch = {});

// JSON report (options, split, per-epoch curves, confusion matrices).
void write_train_report_json(const TrainReport& report, const std::string& path);
// Training curve: loss and accuracy per epoch, training and validation.
void write_train_curve_png(const TrainReport& report, const std::string& path);

// Text table of a confusion matrix (rows true, columns predicted).
std::string confusion_text(const Confusion& c);

}  // namespace aie::aquavisnet
