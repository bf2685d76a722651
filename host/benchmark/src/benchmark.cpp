#include "aie/benchmark/benchmark.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <boost/algorithm/string.hpp>
#include <boost/filesystem.hpp>

#include "aie/eval/evaluate.hpp"
#include "aie/host/json.hpp"
#include "aie/pipeline/run.hpp"

namespace fs = boost::filesystem;

namespace aie::benchmark {

namespace {

const std::set<std::string> kClasses = {"normal", "lowlight", "turbid", "lowlight_turbid"};

std::vector<std::string> table_cells(const std::string& line) {
  std::string s = boost::trim_copy(line);
  if (s.size() < 2 || s.front() != '|') return {};
  s = s.substr(1);
  if (!s.empty() && s.back() == '|') s.pop_back();
  std::vector<std::string> cells;
  boost::split(cells, s, boost::is_any_of("|"));
  for (auto& c : cells) boost::trim(c);
  return cells;
}

bool is_separator(const std::vector<std::string>& cells) {
  for (const auto& c : cells)
    if (c.find_first_not_of("-: ") != std::string::npos) return false;
  return !cells.empty();
}

std::optional<double> first_number(const std::string& cell) {
  for (size_t i = 0; i < cell.size(); ++i) {
    if (std::isdigit(static_cast<unsigned char>(cell[i]))) {
      size_t used = 0;
      try {
        return std::stod(cell.substr(i), &used);
      } catch (const std::exception&) {
        return std::nullopt;
      }
    }
  }
  return std::nullopt;
}

std::string lower(std::string s) {
  boost::to_lower(s);
  return s;
}

double nan_or(double v) { return std::isfinite(v) ? v : NAN; }

std::string fmt(double v, int precision) {
  if (!std::isfinite(v)) return "—";
  std::ostringstream o;
  o << std::fixed << std::setprecision(precision) << v;
  return o.str();
}

// "7.7 (7.1–8.4)" from a spread; the range only with more than one run.
std::string fmt_spread(const Spread& s, int precision, const std::string& unit = "") {
  if (s.count == 0) return "—";
  std::string out = fmt(s.median, precision) + unit;
  if (s.count > 1 && s.max > s.min) out += " (" + fmt(s.min, precision) + "–" + fmt(s.max, precision) + ")";
  return out;
}

template <typename F>
Spread spread_of(const Cell& c, F get) {
  std::vector<double> v;
  for (const auto& r : c.runs) v.push_back(get(r));
  return spread(v);
}

using Labels = std::vector<std::pair<double, std::string>>;

RunFigures figures_of(const aie::pipeline::RunSummary& s, const Labels& truth) {
  RunFigures f;
  f.initialized = s.init_time_s >= 0;
  if (s.has_ate) {
    f.ate_mm = 1000 * s.ate.ate.rms;
    f.scale_drift = nan_or(s.ate.scale_drift);
    if (!s.window_ate.rms.empty()) {
      f.window_median_mm = 1000 * s.window_ate.stats.median;
      f.window_max_mm = 1000 * s.window_ate.stats.max;
    }
  }
  const double n = std::max(1, s.frames_total);
  f.largest_map_pct = 100.0 * s.frames_in_largest_map / n;
  f.any_map_pct = 100.0 * s.frames_tracked / n;
  f.maps = s.maps;
  f.init_s = f.initialized ? s.init_time_s : NAN;
  f.fps = s.fps;
  f.peak_rss_mb = s.peak_rss_mb;
  if (!truth.empty() && !s.frame_labels.empty()) f.labels = label_accuracy(truth, s.frame_labels);
  return f;
}

// Right / total per class over all runs of a cell, as "normal 98% (600)".
std::string labels_cell(const Cell& c) {
  std::map<std::string, std::pair<int, int>> sum;
  for (const auto& r : c.runs)
    for (const auto& [cls, rt] : r.labels.per_class) {
      sum[cls].first += rt.first;
      sum[cls].second += rt.second;
    }
  if (sum.empty()) return "—";
  std::string out;
  for (const auto& [cls, rt] : sum) {
    if (!out.empty()) out += ", ";
    out += cls + " " + fmt(100.0 * rt.first / std::max(1, rt.second), 0) + "%";
  }
  return out;
}

}  // namespace

std::map<std::string, ReferenceRow> read_reference_table(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the reference results table");
  std::map<std::string, ReferenceRow> rows;
  std::string line;
  int no = 0;
  std::vector<std::string> header;
  bool in_table = false, found = false;
  int ate = -1, tracked = -1, maps = -1;
  while (std::getline(in, line)) {
    ++no;
    auto cells = table_cells(line);
    if (cells.empty()) {
      if (found) break;  // the first matching table only
      in_table = false;
      header.clear();
      continue;
    }
    if (header.empty()) {
      header = cells;
      const std::string first = lower(header[0]);
      ate = tracked = maps = -1;
      for (size_t i = 0; i < header.size(); ++i) {
        const std::string h = lower(header[i]);
        if (h.rfind("ate", 0) == 0 && ate < 0) ate = static_cast<int>(i);  // "ATE RMS (mm)", not "water"
        if (h.find("tracked") != std::string::npos) tracked = static_cast<int>(i);
        if (h == "maps") maps = static_cast<int>(i);
      }
      in_table = (first == "folder" || first == "sequence") && ate >= 0;
      continue;
    }
    if (!in_table || is_separator(cells)) continue;
    if (cells.size() < header.size())
      throw std::runtime_error(path + ":" + std::to_string(no) + ": the row has " + std::to_string(cells.size()) +
                               " cells, the header " + std::to_string(header.size()));
    found = true;
    ReferenceRow r;
    r.sequence = cells[0];
    r.ate_mm = first_number(cells[static_cast<size_t>(ate)]);
    if (tracked >= 0) r.tracked_pct = first_number(cells[static_cast<size_t>(tracked)]);
    if (maps >= 0) r.maps = cells[static_cast<size_t>(maps)];
    rows[r.sequence] = r;
  }
  if (!found)
    throw std::runtime_error(path + ": no results table (a Markdown table whose first column is 'folder' or "
                                    "'sequence' and that has an ATE column)");
  return rows;
}

std::vector<std::pair<double, std::string>> read_labels(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the labels");
  std::vector<std::pair<double, std::string>> out;
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    ++no;
    const auto p = line.find_first_not_of(" \t\r");
    if (p == std::string::npos || line[p] == '#') continue;
    std::istringstream s(line);
    double t = 0;
    std::string cls;
    if (!(s >> t >> cls) || !std::isfinite(t))
      throw std::runtime_error(path + ":" + std::to_string(no) + ": expected 'timestamp class', got '" + line + "'");
    if (!kClasses.count(cls))
      throw std::runtime_error(path + ":" + std::to_string(no) + ": unknown class '" + cls +
                               "' (expected normal, lowlight, turbid or lowlight_turbid)");
    out.emplace_back(t, cls);
  }
  std::sort(out.begin(), out.end());
  return out;
}

double LabelAccuracy::overall() const {
  int right = 0, total = 0;
  for (const auto& [cls, rt] : per_class) right += rt.first, total += rt.second;
  return total ? static_cast<double>(right) / total : NAN;
}

LabelAccuracy label_accuracy(const std::vector<std::pair<double, std::string>>& truth,
                             const std::vector<std::pair<double, std::string>>& predicted, double max_dt) {
  LabelAccuracy a;
  for (const auto& [t, label] : predicted) {
    auto it = std::lower_bound(truth.begin(), truth.end(), std::make_pair(t - max_dt, std::string()));
    const std::pair<double, std::string>* best = nullptr;
    for (; it != truth.end() && it->first <= t + max_dt; ++it)
      if (!best || std::abs(it->first - t) < std::abs(best->first - t)) best = &*it;
    if (!best) continue;
    auto& rt = a.per_class[best->second];
    ++rt.second;
    if (label == best->second) ++rt.first;
  }
  return a;
}

std::vector<Sequence> find_sequences(const std::string& dir, const std::vector<std::string>& only) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir + ": not a folder of sequences");
  std::vector<Sequence> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!fs::is_directory(e.path())) continue;
    Sequence s;
    s.name = e.path().filename().string();
    if (fs::is_regular_file(e.path() / "rgb.txt")) {
      s.dataset = e.path().string();
    } else {
      for (const char* v : {"video.mp4", "video.avi", "video.mkv", "video.mov"})
        if (fs::is_regular_file(e.path() / v)) {
          s.dataset = (e.path() / v).string();
          break;
        }
    }
    if (s.dataset.empty()) continue;  // not a sequence
    if (fs::is_regular_file(e.path() / "labels.txt")) s.labels = (e.path() / "labels.txt").string();
    out.push_back(s);
  }
  std::sort(out.begin(), out.end(), [](const Sequence& a, const Sequence& b) { return a.name < b.name; });
  if (!only.empty()) {
    std::vector<Sequence> kept;
    for (const auto& name : only) {
      auto it = std::find_if(out.begin(), out.end(), [&](const Sequence& s) { return s.name == name; });
      if (it == out.end()) throw std::runtime_error(dir + ": no sequence '" + name + "'");
      kept.push_back(*it);
    }
    out = kept;
  }
  if (out.empty())
    throw std::runtime_error(dir + ": no sequences (folders with rgb.txt or video.mp4, groundtruth.txt, camera.yaml)");
  return out;
}

Spread spread(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  Spread s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  const auto stats = aie::eval::error_stats(v);
  s.median = stats.median;
  s.min = stats.min;
  s.max = stats.max;
  return s;
}

Result run_benchmark(const Options& o) {
  if (o.runs < 1) throw std::runtime_error("benchmark: runs must be at least 1");
  if (o.missions.empty()) throw std::runtime_error("benchmark: no missions");
  Result res;
  const auto sequences = find_sequences(o.sequences_dir, o.only);
  res.reference_path = o.reference;
  if (res.reference_path.empty() && fs::is_regular_file(fs::path(o.sequences_dir) / "README.md"))
    res.reference_path = (fs::path(o.sequences_dir) / "README.md").string();
  if (!res.reference_path.empty()) {
    try {
      res.reference = read_reference_table(res.reference_path);
    } catch (const std::runtime_error& e) {
      if (!o.reference.empty()) throw;  // asked for: a bad file is an error
      if (!o.quiet) std::cerr << "benchmark: no reference figures: " << e.what() << '\n';
      res.reference_path.clear();
    }
  }
  std::map<std::string, Labels> truth;  // read before the first run: a bad file costs no run
  for (const auto& seq : sequences)
    if (!seq.labels.empty()) truth[seq.name] = read_labels(seq.labels);
  const int total = static_cast<int>(sequences.size() * o.missions.size()) * o.runs;
  int done = 0;
  for (const auto& seq : sequences) {
    for (const auto& mission : o.missions) {
      Cell cell;
      cell.sequence = seq.name;
      cell.mission = mission;
      for (int k = 0; k < o.runs; ++k) {
        aie::pipeline::RunOptions ro;
        ro.mission = mission;
        ro.dataset = seq.dataset;
        ro.out_dir = (fs::path(o.out_dir) / "runs" / (seq.name + "__" + mission + "__" + std::to_string(k + 1))).string();
        ro.deterministic = o.deterministic;
        ro.max_frames = o.max_frames;
        ro.plugin_paths = o.plugin_paths;
        ro.quiet = o.quiet;
        ro.progress = o.progress;
        if (!o.quiet)
          std::cerr << "[" << ++done << "/" << total << "] " << mission << " on " << seq.name << ", run " << k + 1
                    << " of " << o.runs << '\n';
        const auto summary = aie::pipeline::run(ro);
        cell.runs.push_back(figures_of(summary, truth[seq.name]));
      }
      res.cells.push_back(cell);
    }
  }
  if (!o.out_dir.empty()) {
    fs::create_directories(o.out_dir);
    const auto md = (fs::path(o.out_dir) / "results.md").string();
    const auto js = (fs::path(o.out_dir) / "results.json").string();
    std::ofstream(md) << markdown_table(res);
    std::ofstream(js) << to_json(res) << '\n';
  }
  return res;
}

std::string markdown_table(const Result& r) {
  std::ostringstream md;
  md << "| sequence | system | runs | ATE RMS, largest map (mm) | 5 s windows, median / worst (mm) | scale drift "
        "| in largest map | in any map | maps | init (s) | fps | labels right |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::string last;
  auto reference_row = [&](const std::string& seq) {
    auto it = r.reference.find(seq);
    if (it == r.reference.end()) return;
    const auto& ref = it->second;
    md << "| " << seq << " | ORB-SLAM3 (stored) | — | " << (ref.ate_mm ? fmt(*ref.ate_mm, 1) : "—")
       << " | — | — | — | " << (ref.tracked_pct ? fmt(*ref.tracked_pct, 1) + "%" : "—") << " | "
       << (ref.maps.empty() ? "—" : ref.maps) << " | — | — | — |\n";
  };
  for (const auto& c : r.cells) {
    if (c.sequence != last) {
      if (!last.empty()) reference_row(last);
      last = c.sequence;
    }
    const auto ate = spread_of(c, [](const RunFigures& f) { return f.ate_mm; });
    const auto wmed = spread_of(c, [](const RunFigures& f) { return f.window_median_mm; });
    const auto wmax = spread_of(c, [](const RunFigures& f) { return f.window_max_mm; });
    const auto drift = spread_of(c, [](const RunFigures& f) { return f.scale_drift; });
    const auto largest = spread_of(c, [](const RunFigures& f) { return f.largest_map_pct; });
    const auto any = spread_of(c, [](const RunFigures& f) { return f.any_map_pct; });
    const auto maps = spread_of(c, [](const RunFigures& f) { return static_cast<double>(f.maps); });
    const auto init = spread_of(c, [](const RunFigures& f) { return f.init_s; });
    const auto fps = spread_of(c, [](const RunFigures& f) { return f.fps; });
    md << "| " << c.sequence << " | " << c.mission << " | " << c.runs.size() << " | " << fmt_spread(ate, 1) << " | "
       << fmt(wmed.median, 1) << " / " << fmt(wmax.median, 1) << " | " << fmt_spread(drift, 3) << " | "
       << fmt_spread(largest, 1, "%") << " | " << fmt_spread(any, 1, "%") << " | " << fmt_spread(maps, 0) << " | "
       << fmt_spread(init, 2) << " | " << fmt_spread(fps, 1) << " | " << labels_cell(c) << " |\n";
  }
  if (!last.empty()) reference_row(last);
  return md.str();
}

std::string to_json(const Result& r) {
  using aie::host::JsonObject;
  auto spread_json = [](const Spread& s) {
    JsonObject j;
    j.add("median", s.median).add("min", s.min).add("max", s.max).add("count", s.count);
    return j;
  };
  std::vector<std::string> cells;
  for (const auto& c : r.cells) {
    std::vector<std::string> runs;
    for (const auto& f : c.runs) {
      JsonObject labels;
      for (const auto& [cls, rt] : f.labels.per_class) {
        JsonObject l;
        l.add("right", rt.first).add("total", rt.second);
        labels.add(cls, l);
      }
      JsonObject j;
      j.add("initialized", f.initialized)
          .add("ate_rms_mm", f.ate_mm)
          .add("window_rms_median_mm", f.window_median_mm)
          .add("window_rms_max_mm", f.window_max_mm)
          .add("scale_drift", f.scale_drift)
          .add("largest_map_percent", f.largest_map_pct)
          .add("any_map_percent", f.any_map_pct)
          .add("maps", f.maps)
          .add("init_time_s", f.init_s)
          .add("fps", f.fps)
          .add("peak_rss_mb", f.peak_rss_mb)
          .add("labels", labels);
      runs.push_back(j.str());
    }
    JsonObject j;
    j.add("sequence", c.sequence)
        .add("mission", c.mission)
        .add("ate_rms_mm", spread_json(spread_of(c, [](const RunFigures& f) { return f.ate_mm; })))
        .add("largest_map_percent", spread_json(spread_of(c, [](const RunFigures& f) { return f.largest_map_pct; })))
        .add("runs", runs);
    cells.push_back(j.str());
  }
  std::vector<std::string> refs;
  for (const auto& [name, ref] : r.reference) {
    JsonObject j;
    j.add("sequence", name);
    if (ref.ate_mm) j.add("ate_rms_mm", *ref.ate_mm); else j.raw("ate_rms_mm", "null");
    if (ref.tracked_pct) j.add("tracked_percent", *ref.tracked_pct); else j.raw("tracked_percent", "null");
    j.add("maps", ref.maps);
    refs.push_back(j.str());
  }
  JsonObject out;
  out.add("cells", cells).add("reference", refs).add("reference_file", r.reference_path);
  return out.str();
}

}  // namespace aie::benchmark
