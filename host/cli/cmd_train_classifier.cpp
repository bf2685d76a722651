// `aie train-classifier`: trains AquaVisNet on a folder of class subfolders
// and exports ONNX, a JSON report and a training-curve PNG. Needs the build
// with libtorch (target aie_aquavisnet_train); without it, says so.
#include <iostream>
#include <string>

#include <boost/program_options.hpp>

#include "command.hpp"

#ifdef AIE_HAVE_TRAINING
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iomanip>

#include "aie/aquavisnet/train.hpp"
#endif

namespace po = boost::program_options;

namespace {

#ifdef AIE_HAVE_TRAINING
std::string clock_text(double seconds) {
  const long s = seconds > 0 ? static_cast<long>(seconds + 0.5) : 0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  return buf;
}
#endif

int run_train_classifier(int argc, char** argv) {
  po::options_description opts(
      "aie train-classifier --data DIR --out MODEL.onnx [options]\n"
      "Trains AquaVisNet (paper Table 1) on DIR/{normal,lowlight,turbid,lowlight_turbid}/\n"
      "and exports ONNX for the aquavisnet plugin. Options");
  std::string data, out, init, val_data, report_path, curve_path, optimizer = "sgd", lr_schedule = "constant";
  double lr_min_fraction = 0.01;
  bool augment = false;
  int epochs = 10, batch = 32, threads = 2;
  double lr = 0.001, momentum = 0.9, val_fraction = 0.3;
  int64_t max_per_class = 0;
  uint64_t seed = 42;
  bool quiet = false;
  opts.add_options()
      ("help,h", "show this help")
      ("data", po::value(&data), "folder of class subfolders (e.g. from aie simulate --classifier-set)")
      ("out", po::value(&out), "ONNX model to write")
      ("init", po::value(&init), "start from this ONNX model (fine-tuning on the current site's images)")
      ("val-data", po::value(&val_data),
       "validate on this folder of class subfolders (all of it) and train on all of --data")
      ("epochs", po::value(&epochs)->default_value(10), "epochs")
      ("batch", po::value(&batch)->default_value(32), "batch size")
      ("optimizer", po::value(&optimizer)->default_value("sgd"), "sgd (the paper's) or adam")
      ("lr", po::value(&lr)->default_value(0.001), "initial learning rate")
      ("momentum", po::value(&momentum)->default_value(0.9), "SGD momentum (0 = plain SGD)")
      ("lr-schedule", po::value(&lr_schedule)->default_value("constant"),
       "constant (the paper's) or cosine (per batch, from --lr down to --lr-min-fraction x --lr)")
      ("lr-min-fraction", po::value(&lr_min_fraction)->default_value(0.01), "cosine schedule's final share of --lr")
      ("augment", po::bool_switch(&augment),
       "augment training images: horizontal flip, brightness x0.9-1.1, channel gain x0.95-1.05")
      ("val-fraction", po::value(&val_fraction)->default_value(0.3), "share of each class held out for validation")
      ("max-per-class", po::value(&max_per_class)->default_value(0), "use at most this many images per class (0 = all the balance allows)")
      ("seed", po::value(&seed)->default_value(42), "seed for the split, the shuffling and the initial weights")
      ("threads", po::value(&threads)->default_value(2), "libtorch threads")
      ("report", po::value(&report_path), "JSON report (default: MODEL with .json)")
      ("curve", po::value(&curve_path), "training curve PNG (default: MODEL with .png)")
      ("quiet,q", po::bool_switch(&quiet), "no progress output");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, opts), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "aie train-classifier: " << e.what() << "\n\n" << opts;
    return 2;
  }
  if (vm.count("help")) {
    std::cout << opts;
#ifndef AIE_HAVE_TRAINING
    std::cout << "\nThis build has no training support (libtorch was not found at configure time).\n";
#endif
    return 0;
  }
#ifndef AIE_HAVE_TRAINING
  (void)quiet;
  std::cerr << "aie train-classifier: this build has no training support: libtorch was not found when it was\n"
               "configured. Install Debian's libtorch-dev (apt-get install libtorch-dev) and re-run cmake.\n";
  return 1;
#else
  if (data.empty() || out.empty()) {
    std::cerr << "aie train-classifier: --data and --out are required\n\n" << opts;
    return 2;
  }
  namespace fs = std::filesystem;
  if (report_path.empty()) report_path = fs::path(out).replace_extension(".json").string();
  if (curve_path.empty()) curve_path = fs::path(out).replace_extension(".png").string();
  aie::aquavisnet::TrainOptions o;
  o.data_dir = data;
  o.out_model = out;
  o.init_model = init;
  o.val_dir = val_data;
  o.epochs = epochs;
  o.batch_size = batch;
  o.learning_rate = lr;
  o.momentum = momentum;
  o.optimizer = optimizer;
  o.val_fraction = val_fraction;
  o.max_per_class = max_per_class;
  o.seed = seed;
  o.threads = threads;
  o.lr_schedule = lr_schedule;
  o.lr_min_fraction = lr_min_fraction;
  o.augment = augment;
  const bool tty = isatty(STDERR_FILENO) != 0;
  auto on_step = [&](const aie::aquavisnet::TrainProgress& p) {
    if (quiet) return;
    const bool last = p.step == p.steps;
    // Not a terminal (a log file): one line per tenth of an epoch instead of
    // a redrawn bar.
    const int64_t tenth = std::max<int64_t>(p.steps / 10, 1);
    if (!tty && !last && p.step % tenth != 0) return;
    constexpr int width = 24;
    const int filled = static_cast<int>(width * p.step / std::max<int64_t>(p.steps, 1));
    std::cerr << (tty ? "\r" : "") << "epoch " << p.epoch << "/" << p.epochs << " [" << std::string(filled, '#')
              << std::string(width - filled, '.') << "] " << p.step << "/" << p.steps << std::fixed
              << std::setprecision(4) << " loss " << p.running_loss << std::setprecision(3) << " acc "
              << p.running_accuracy << std::setprecision(1) << "  " << p.images_per_second << " img/s  ETA "
              << clock_text(p.eta_seconds) << "   " << (tty ? "" : "\n") << std::flush;
  };
  auto on_epoch = [&](const aie::aquavisnet::EpochStats& e) {
    if (quiet) return;
    if (tty) std::cerr << "\n";
    std::cout << "epoch " << e.epoch << ": train loss " << std::fixed << std::setprecision(4) << e.train_loss
              << " acc " << e.train_accuracy << " | val loss " << e.val_loss << " acc " << e.val_accuracy
              << " | lr " << std::setprecision(6) << e.learning_rate << " | " << std::setprecision(1)
              << e.images_per_second << " img/s, " << e.seconds << " s\n"
              << std::flush;
  };
  if (!quiet) std::cerr << "loading images from " << data << " ...\n";
  const auto report = aie::aquavisnet::train_classifier(o, on_step, on_epoch);
  aie::aquavisnet::write_train_report_json(report, report_path);
  aie::aquavisnet::write_train_curve_png(report, curve_path);
  if (!quiet) {
    std::cout << "split: " << report.split.train.size() << " training, " << report.split.val.size()
              << " validation images (" << report.split.per_class_train << "+" << report.split.per_class_val
              << " per class, " << report.split.unused << " unused to keep the balance)\n";
    for (const auto& m : report.split.missing_classes) std::cout << "warning: no images of class " << m << "\n";
    std::cout << "validation confusion (rows true, columns predicted):\n"
              << aie::aquavisnet::confusion_text(report.val_confusion) << "validation accuracy "
              << std::setprecision(4) << report.val_confusion.accuracy() * 100.0 << "%\n"
              << "wrote " << out << ", " << report_path << ", " << curve_path << " (" << std::setprecision(1)
              << report.total_seconds << " s)\n";
  }
  return 0;
#endif
}

}  // namespace

// AIE_COMMAND pastes the name into an identifier, which a hyphen breaks.
static const ::aie::cli::Registrar train_classifier_registrar("train-classifier",
#ifdef AIE_HAVE_TRAINING
                                                              "train the AquaVisNet classifier (libtorch) and export ONNX",
#else
                                                              "not built: libtorch was not found at configure time",
#endif
                                                              run_train_classifier);
