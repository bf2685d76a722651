#include "aie/enhance_tables/enhance_tables.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <boost/filesystem.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/dataset/sequence.hpp"
#include "aie/host/json.hpp"
#include "aie/host/plugin_instance.hpp"
#include "aie/metrics/metrics.hpp"

namespace fs = boost::filesystem;

namespace aie::enhance_tables {

namespace {

constexpr double kNoFigure = std::numeric_limits<double>::quiet_NaN();

// printf's formatting into a string.
template <typename... Args>
std::string printf_string(const char* format, Args... args) {
  const int n = std::snprintf(nullptr, 0, format, args...);
  if (n <= 0) return "";
  std::string s(static_cast<size_t>(n) + 1, '\0');
  std::snprintf(s.data(), s.size(), format, args...);
  s.pop_back();
  return s;
}

double mean_of(double sum, int count) { return count > 0 ? sum / count : 0.0; }

void add_measure(Method& m, const cv::Mat& img) {
  const auto q = aie::metrics::measure(img);
  m.sum_uciqe += q.uciqe;
  m.sum_uiqm += q.uiqm;
  m.sum_brightness += q.brightness;
  ++m.count;
}

std::string describe_set(size_t images, const std::vector<std::string>& folders) {
  return std::to_string(images) + " images from " + folders.front() +
         (folders.size() > 1 ? " and " + std::to_string(folders.size() - 1) + " more folder(s)" : "");
}

// Every readable image through `measure_all` (which adds one measure to each
// method); unreadable ones are listed in the table and left out.
void measure_images(Table& t, const std::vector<std::string>& files, const ProgressFn& progress,
                    const std::function<void(const cv::Mat&)>& measure_all) {
  size_t done = 0;
  for (const auto& path : files) {
    const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
    if (img.empty()) {
      t.unreadable.push_back(path);
      continue;
    }
    measure_all(img);
    ++t.images;
    if (progress) progress(++done, files.size());
  }
}

}  // namespace

double Method::mean_uciqe() const { return mean_of(sum_uciqe, count); }
double Method::mean_uiqm() const { return mean_of(sum_uiqm, count); }
double Method::mean_brightness() const { return mean_of(sum_brightness, count); }

Folders shared_data_folders(const std::string& data_root) {
  const fs::path root(data_root);
  Folders f;
  f.low_light.push_back((root / "underwater/OceanDark2/images").string());
  f.turbid.push_back((root / "underwater/U45/raw_by_condition/haze").string());
  f.turbid.push_back((root / "underwater/RUIE/UIQS/E").string());
  return f;
}

std::vector<std::string> collect_images(const std::vector<std::string>& folders, int limit_per_folder) {
  std::vector<std::string> files;
  for (const auto& d : folders) {
    auto f = aie::dataset::list_image_files(d);
    if (limit_per_folder > 0 && static_cast<int>(f.size()) > limit_per_folder) f.resize(limit_per_folder);
    files.insert(files.end(), f.begin(), f.end());
  }
  return files;
}

aie::v1::ParamSet plain_dcp_params() {
  aie::v1::ParamSet ps;
  auto* p = ps.add_params();
  p->set_name("chromatic_check");
  p->set_flag(false);
  p = ps.add_params();
  p->set_name("clarity");
  p->set_number(0.0);
  return ps;
}

Table low_light_table(const aie::host::PluginRegistry& registry, const std::vector<std::string>& folders,
                      int limit_per_folder, const aie::v1::ParamSet& sub_clahe_params, double clip,
                      const ProgressFn& progress) {
  const auto files = collect_images(folders, limit_per_folder);
  aie::host::Enhancer sub_clahe(registry.get("clahe_sub", AIE_KIND_ENHANCER, "enhance-tables"), sub_clahe_params);
  const auto clahe = cv::createCLAHE(clip, cv::Size(8, 8));
  Table t;
  t.id = "2";
  t.title = "Table 2: reference-free quality of underwater low-light images (means)";
  t.set_description = describe_set(files.size(), folders);
  t.methods = {{"Original low-light image", 0.4221, 1.7651},
               {"CLAHE (OpenCV, gray)", 0.2447, 0.1764},
               {"CLAHE (OpenCV, per B,G,R)", kNoFigure, kNoFigure},
               {"SUB-CLAHE (clahe_sub)", 0.5423, 2.2758}};
  measure_images(t, files, progress, [&](const cv::Mat& img) {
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
  });
  return t;
}

Table turbid_table(const aie::host::PluginRegistry& registry, const std::vector<std::string>& folders,
                   int limit_per_folder, const aie::v1::ParamSet& dcp_uti_params, const ProgressFn& progress) {
  const auto files = collect_images(folders, limit_per_folder);
  aie::host::Enhancer dcp(registry.get("dcp_uti", AIE_KIND_ENHANCER, "enhance-tables"), plain_dcp_params());
  aie::host::Enhancer dcp_uti(registry.get("dcp_uti", AIE_KIND_ENHANCER, "enhance-tables"), dcp_uti_params);
  Table t;
  t.id = "3";
  t.title = "Table 3: reference-free quality of underwater turbid images (means)";
  t.set_description = describe_set(files.size(), folders);
  t.methods = {{"Original turbid image", 0.4384, 1.9321},
               {"DCP (He et al.: dcp_uti, no check, clarity 0)", 0.5023, 2.0919},
               {"DCP-UTI (dcp_uti)", 0.5773, 2.5612}};
  measure_images(t, files, progress, [&](const cv::Mat& img) {
    add_measure(t.methods[0], img);
    cv::Mat plain, restored;
    dcp.enhance(img, plain);
    add_measure(t.methods[1], plain);
    dcp_uti.enhance(img, restored);
    add_measure(t.methods[2], restored);
  });
  return t;
}

std::string format_table(const Table& t) {
  std::string s = "\n" + t.title + "\n" + t.set_description + "\n";
  s += printf_string("%-46s %8s %8s %11s   %13s %11s\n", "Method", "UCIQE", "UIQM", "brightness", "paper UCIQE",
                     "paper UIQM");
  for (const auto& m : t.methods) {
    s += printf_string("%-46s %8.4f %8.4f %11.4f   ", m.name.c_str(), m.mean_uciqe(), m.mean_uiqm(),
                       m.mean_brightness());
    if (std::isnan(m.paper_uciqe))
      s += printf_string("%13s %11s\n", "-", "-");
    else
      s += printf_string("%13.4f %11.4f\n", m.paper_uciqe, m.paper_uiqm);
  }
  const Method& first = t.methods.front();
  const Method& last = t.methods.back();
  if (first.count > 0 && last.count > 0 && first.sum_uciqe != 0 && first.sum_uiqm != 0)
    s += printf_string("%s vs original: UCIQE %+.2f%%, UIQM %+.2f%%\n", last.name.c_str(),
                       100.0 * (last.sum_uciqe / first.sum_uciqe - 1.0),
                       100.0 * (last.sum_uiqm / first.sum_uiqm - 1.0));
  return s;
}

std::string json_records(const Table& t) {
  std::string s;
  for (const auto& m : t.methods) {
    s += aie::host::JsonObject()
             .add("table", t.id)
             .add("method", m.name)
             .add("images", m.count)
             .add("uciqe", m.mean_uciqe())
             .add("uiqm", m.mean_uiqm())
             .add("brightness", m.mean_brightness())
             .add("paper_uciqe", m.paper_uciqe)
             .add("paper_uiqm", m.paper_uiqm)
             .str() +
         '\n';
  }
  return s;
}

}  // namespace aie::enhance_tables
