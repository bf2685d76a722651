// aie enhance-tables: the paper's Tables 2 and 3 on real images. Low light:
// original, OpenCV CLAHE (on gray, and per channel), SUB-CLAHE; turbid:
// original, plain DCP (He et al.), DCP-UTI. Means of UCIQE and UIQM over
// each set. The enhancers are the clahe_sub and dcp_uti plugins, loaded
// like any other plugin.
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <boost/filesystem.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/host/json.hpp"
#include "aie/host/plugin_instance.hpp"
#include "aie/metrics/metrics.hpp"
#include "command.hpp"
#include "common.hpp"

namespace {

namespace fs = boost::filesystem;

struct Method {
  std::string name;
  double paper_uciqe, paper_uiqm;  // the paper's Table 2/3 value, NaN if none
  double sum_uciqe = 0, sum_uiqm = 0, sum_brightness = 0;
  int count = 0;
};

struct Table {
  std::string title, set_description;
  std::vector<Method> methods;
  int images = 0;
};

double nan() { return std::numeric_limits<double>::quiet_NaN(); }

void add_measure(Method& m, const cv::Mat& img) {
  const auto q = aie::metrics::measure(img);
  m.sum_uciqe += q.uciqe;
  m.sum_uiqm += q.uiqm;
  m.sum_brightness += q.brightness;
  ++m.count;
}

std::vector<std::string> collect(const std::vector<std::string>& dirs, int limit) {
  std::vector<std::string> files;
  for (const auto& d : dirs) {
    auto f = aie::cli::list_image_files(d);
    if (limit > 0 && static_cast<int>(f.size()) > limit) f.resize(limit);
    files.insert(files.end(), f.begin(), f.end());
  }
  return files;
}

aie::v1::ParamSet to_params(const std::vector<std::string>& assignments) {
  aie::v1::ParamSet ps;
  for (const auto& a : assignments) *ps.add_params() = aie::cli::parse_param_assignment(a);
  return ps;
}

void print_table(const Table& t) {
  std::printf("\n%s\n%s\n", t.title.c_str(), t.set_description.c_str());
  std::printf("%-46s %8s %8s %11s   %13s %11s\n", "Method", "UCIQE", "UIQM", "brightness", "paper UCIQE",
              "paper UIQM");
  for (const auto& m : t.methods) {
    const double n = std::max(m.count, 1);
    std::printf("%-46s %8.4f %8.4f %11.4f   ", m.name.c_str(), m.sum_uciqe / n, m.sum_uiqm / n,
                m.sum_brightness / n);
    if (std::isnan(m.paper_uciqe))
      std::printf("%13s %11s\n", "-", "-");
    else
      std::printf("%13.4f %11.4f\n", m.paper_uciqe, m.paper_uiqm);
  }
  const Method& first = t.methods.front();
  const Method& last = t.methods.back();
  if (first.count > 0 && last.count > 0 && first.sum_uciqe != 0 && first.sum_uiqm != 0)
    std::printf("%s vs original: UCIQE %+.2f%%, UIQM %+.2f%%\n", last.name.c_str(),
                100.0 * (last.sum_uciqe / first.sum_uciqe - 1.0), 100.0 * (last.sum_uiqm / first.sum_uiqm - 1.0));
}

void print_json(const Table& t, const std::string& id) {
  for (const auto& m : t.methods) {
    const double n = std::max(m.count, 1);
    std::cout << aie::host::JsonObject()
                     .add("table", id)
                     .add("method", m.name)
                     .add("images", m.count)
                     .add("uciqe", m.sum_uciqe / n)
                     .add("uiqm", m.sum_uiqm / n)
                     .add("brightness", m.sum_brightness / n)
                     .add("paper_uciqe", m.paper_uciqe)
                     .add("paper_uiqm", m.paper_uiqm)
                     .str()
              << '\n';
  }
}

class Progress {
 public:
  Progress(bool on, std::string label, size_t total)
      : on_(on), label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()) {}
  void step(size_t done) {
    if (!on_) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = s > 0 ? done / s : 0;
    const double eta = rate > 0 ? (total_ - done) / rate : 0;
    std::fprintf(stderr, "\r%s: %zu/%zu images, %.1f img/s, ETA %.0f s   ", label_.c_str(), done, total_, rate, eta);
    if (done == total_) std::fprintf(stderr, "\n");
  }

 private:
  bool on_;
  std::string label_;
  size_t total_;
  std::chrono::steady_clock::time_point start_;
};

int run_enhance_tables(int argc, char** argv) {
  namespace po = aie::cli::po;
  po::options_description desc("aie enhance-tables");
  desc.add_options()("help,h", "show this help")(
      "data", po::value<std::string>(),
      "the shared data folder: low light = underwater/OceanDark2/images, turbid = "
      "underwater/U45/raw_by_condition/haze and underwater/RUIE/UIQS/E")(
      "low-light", po::value<std::vector<std::string>>()->composing(), "a folder of low-light images (repeatable)")(
      "turbid", po::value<std::vector<std::string>>()->composing(), "a folder of turbid images (repeatable)")(
      "clahe-param", po::value<std::vector<std::string>>()->composing(), "name=value for clahe_sub (repeatable)")(
      "dcp-param", po::value<std::vector<std::string>>()->composing(), "name=value for dcp_uti (repeatable)")(
      "clip", po::value<double>()->default_value(2.0), "OpenCV CLAHE clipLimit of the baseline rows (8x8 tiles)")(
      "limit", po::value<int>()->default_value(0), "at most this many images per folder (0: all)")(
      "json", "one JSON record per table row instead of the tables")("quiet,q", "no progress line");
  aie::cli::add_plugin_options(desc);
  po::variables_map vm;
  int rc = 0;
  const std::string usage =
      "aie enhance-tables (--data DIR | --low-light DIR... --turbid DIR...) [--clahe-param k=v]... "
      "[--dcp-param k=v]... [--json]";
  if (!aie::cli::parse_command_line(argc, argv, desc, nullptr, vm, usage, &rc)) return rc;

  std::vector<std::string> low = vm.count("low-light") ? vm["low-light"].as<std::vector<std::string>>()
                                                       : std::vector<std::string>{};
  std::vector<std::string> turbid =
      vm.count("turbid") ? vm["turbid"].as<std::vector<std::string>>() : std::vector<std::string>{};
  if (vm.count("data")) {
    const fs::path root = vm["data"].as<std::string>();
    if (low.empty()) low.push_back((root / "underwater/OceanDark2/images").string());
    if (turbid.empty()) {
      turbid.push_back((root / "underwater/U45/raw_by_condition/haze").string());
      turbid.push_back((root / "underwater/RUIE/UIQS/E").string());
    }
  }
  if (low.empty() && turbid.empty()) {
    std::cerr << "aie enhance-tables: give --data or --low-light / --turbid folders\nusage: " << usage << '\n';
    return 2;
  }
  const double clip = vm["clip"].as<double>();
  if (!(clip >= 1.0 && clip <= 256.0)) {
    std::cerr << "aie enhance-tables: --clip " << clip << " is outside [1, 256]\n";
    return 2;
  }
  const int limit = vm["limit"].as<int>();
  const bool json = vm.count("json") > 0;
  const bool progress = !vm.count("quiet") && aie::cli::stderr_is_terminal();

  const auto registry = aie::cli::make_registry(vm);
  const auto clahe_params = to_params(vm.count("clahe-param") ? vm["clahe-param"].as<std::vector<std::string>>()
                                                              : std::vector<std::string>{});
  auto dcp_uti_params = to_params(vm.count("dcp-param") ? vm["dcp-param"].as<std::vector<std::string>>()
                                                        : std::vector<std::string>{});
  // Plain DCP: He et al.'s background light (no chromatic check), no clarity gain.
  aie::v1::ParamSet plain_dcp_params;
  {
    auto* p = plain_dcp_params.add_params();
    p->set_name("chromatic_check");
    p->set_flag(false);
    p = plain_dcp_params.add_params();
    p->set_name("clarity");
    p->set_number(0.0);
  }

  if (!low.empty()) {
    const auto files = collect(low, limit);
    aie::host::Enhancer sub_clahe(registry.get("clahe_sub", AIE_KIND_ENHANCER, "enhance-tables"), clahe_params);
    const auto clahe = cv::createCLAHE(clip, cv::Size(8, 8));
    Table t;
    t.title = "Table 2: reference-free quality of underwater low-light images (means)";
    t.set_description = std::to_string(files.size()) + " images from " + low.front() +
                        (low.size() > 1 ? " and " + std::to_string(low.size() - 1) + " more folder(s)" : "");
    t.methods = {{"Original low-light image", 0.4221, 1.7651},
                 {"CLAHE (OpenCV, gray)", 0.2447, 0.1764},
                 {"CLAHE (OpenCV, per B,G,R)", nan(), nan()},
                 {"SUB-CLAHE (clahe_sub)", 0.5423, 2.2758}};
    Progress bar(progress, "table 2", files.size());
    size_t done = 0;
    for (const auto& path : files) {
      const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
      if (img.empty()) {
        std::cerr << "aie enhance-tables: " << path << ": cannot read the image\n";
        rc = 1;
        continue;
      }
      add_measure(t.methods[0], img);
      cv::Mat gray, gray_eq, gray_bgr;
      cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY);
      clahe->apply(gray, gray_eq);
      cv::cvtColor(gray_eq, gray_bgr, cv::COLOR_GRAY2BGR);
      add_measure(t.methods[1], gray_bgr);
      cv::Mat planes[3], per_channel;
      cv::split(img, planes);
      for (auto& p : planes) clahe->apply(p, p);
      cv::merge(planes, 3, per_channel);
      add_measure(t.methods[2], per_channel);
      cv::Mat enhanced;
      sub_clahe.enhance(img, enhanced);
      add_measure(t.methods[3], enhanced);
      ++t.images;
      bar.step(++done);
    }
    json ? print_json(t, "2") : print_table(t);
  }

  if (!turbid.empty()) {
    const auto files = collect(turbid, limit);
    aie::host::Enhancer dcp(registry.get("dcp_uti", AIE_KIND_ENHANCER, "enhance-tables"), plain_dcp_params);
    aie::host::Enhancer dcp_uti(registry.get("dcp_uti", AIE_KIND_ENHANCER, "enhance-tables"), dcp_uti_params);
    Table t;
    t.title = "Table 3: reference-free quality of underwater turbid images (means)";
    t.set_description = std::to_string(files.size()) + " images from " + turbid.front() +
                        (turbid.size() > 1 ? " and " + std::to_string(turbid.size() - 1) + " more folder(s)" : "");
    t.methods = {{"Original turbid image", 0.4384, 1.9321},
                 {"DCP (He et al.: dcp_uti, no check, clarity 0)", 0.5023, 2.0919},
                 {"DCP-UTI (dcp_uti)", 0.5773, 2.5612}};
    Progress bar(progress, "table 3", files.size());
    size_t done = 0;
    for (const auto& path : files) {
      const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
      if (img.empty()) {
        std::cerr << "aie enhance-tables: " << path << ": cannot read the image\n";
        rc = 1;
        continue;
      }
      add_measure(t.methods[0], img);
      cv::Mat plain, restored;
      dcp.enhance(img, plain);
      add_measure(t.methods[1], plain);
      dcp_uti.enhance(img, restored);
      add_measure(t.methods[2], restored);
      ++t.images;
      bar.step(++done);
    }
    json ? print_json(t, "3") : print_table(t);
  }
  return rc;
}

}  // namespace

// The name has a hyphen, which AIE_COMMAND's identifier cannot carry.
static const aie::cli::Registrar enhance_tables_registrar(
    "enhance-tables", "the paper's Tables 2-3 (CLAHE / SUB-CLAHE, DCP / DCP-UTI) on real images",
    run_enhance_tables);
