// aie enhance-tables: the paper's Tables 2 and 3 on real images
// (host/enhance_tables).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "aie/enhance_tables/enhance_tables.hpp"
#include "command.hpp"
#include "common.hpp"

namespace {

// "table 2: 12/40 images, 3.1 img/s, ETA 9 s" on stderr.
class ProgressLine {
 public:
  ProgressLine(bool on, std::string label)
      : on_(on), label_(std::move(label)), start_(std::chrono::steady_clock::now()) {}
  void operator()(size_t done, size_t total) const {
    if (!on_) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = s > 0 ? done / s : 0;
    const double eta = rate > 0 ? (total - done) / rate : 0;
    std::fprintf(stderr, "\r%s: %zu/%zu images, %.1f img/s, ETA %.0f s   ", label_.c_str(), done, total, rate, eta);
    if (done == total) std::fprintf(stderr, "\n");
  }

 private:
  bool on_;
  std::string label_;
  std::chrono::steady_clock::time_point start_;
};

std::vector<std::string> strings_of(const aie::cli::po::variables_map& vm, const char* option) {
  return vm.count(option) ? vm[option].as<std::vector<std::string>>() : std::vector<std::string>{};
}

aie::v1::ParamSet to_params(const std::vector<std::string>& assignments) {
  aie::v1::ParamSet ps;
  for (const auto& a : assignments) *ps.add_params() = aie::cli::parse_param_assignment(a);
  return ps;
}

// The table as asked for; 1 when an image could not be read (it is left out).
int print(const aie::enhance_tables::Table& t, bool json) {
  for (const auto& path : t.unreadable) std::cerr << "aie enhance-tables: " << path << ": cannot read the image\n";
  std::cout << (json ? aie::enhance_tables::json_records(t) : aie::enhance_tables::format_table(t)) << std::flush;
  return t.unreadable.empty() ? 0 : 1;
}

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

  aie::enhance_tables::Folders folders{strings_of(vm, "low-light"), strings_of(vm, "turbid")};
  if (vm.count("data")) {
    const auto shared = aie::enhance_tables::shared_data_folders(vm["data"].as<std::string>());
    if (folders.low_light.empty()) folders.low_light = shared.low_light;
    if (folders.turbid.empty()) folders.turbid = shared.turbid;
  }
  if (folders.low_light.empty() && folders.turbid.empty()) {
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
  // Both tables' parameters are read first: a bad one costs no table's time.
  const auto clahe_params = to_params(strings_of(vm, "clahe-param"));
  const auto dcp_uti_params = to_params(strings_of(vm, "dcp-param"));

  if (!folders.low_light.empty()) {
    const auto t = aie::enhance_tables::low_light_table(registry, folders.low_light, limit, clahe_params, clip,
                                                        ProgressLine(progress, "table 2"));
    rc = std::max(rc, print(t, json));
  }
  if (!folders.turbid.empty()) {
    const auto t = aie::enhance_tables::turbid_table(registry, folders.turbid, limit, dcp_uti_params,
                                                     ProgressLine(progress, "table 3"));
    rc = std::max(rc, print(t, json));
  }
  return rc;
}

}  // namespace

// The name has a hyphen, which AIE_COMMAND's identifier cannot carry.
static const aie::cli::Registrar enhance_tables_registrar(
    "enhance-tables", "the paper's Tables 2-3 (CLAHE / SUB-CLAHE, DCP / DCP-UTI) on real images",
    run_enhance_tables);
