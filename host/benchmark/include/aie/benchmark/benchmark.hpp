// `aie benchmark`: the missions over a folder of sequences that the team did
// not make, N runs each as a user runs them (threaded), reported as the
// median and spread beside a reference system's stored results (ORB-SLAM3's,
// from the folder's README), with the error split into drift and local error
// and the classifier's accuracy against the sequences' per-frame labels.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace aie::benchmark {

// One row of a reference results table (another system's measured figures).
struct ReferenceRow {
  std::string sequence;
  std::optional<double> ate_mm;       // over its largest map
  std::optional<double> tracked_pct;  // frames with a pose
  std::string maps;                   // as written ("1", "1–2")
};

// Reads the first Markdown table of `path` whose header's first cell is
// "folder" or "sequence" and that has a column whose header starts with "ATE";
// "tracked" and "maps" columns are read where present. Numbers are
// taken from the cell's first number ("~50%" -> 50). Throws
// std::runtime_error naming the file when it cannot be read or has no such
// table, and naming file:line for a row with fewer cells than the header.
std::map<std::string, ReferenceRow> read_reference_table(const std::string& path);

// A per-frame water label file: "timestamp class ..." per line, '#' comments.
// Throws std::runtime_error naming file:line for a malformed line or an
// unknown class.
std::vector<std::pair<double, std::string>> read_labels(const std::string& path);

// Right and total frames per true class, matching each labelled frame of a
// run to the truth within max_dt; frames without a truth are not counted.
struct LabelAccuracy {
  std::map<std::string, std::pair<int, int>> per_class;  // class -> (right, total)
  double overall() const;                                // NaN with no frame
};
LabelAccuracy label_accuracy(const std::vector<std::pair<double, std::string>>& truth,
                             const std::vector<std::pair<double, std::string>>& predicted, double max_dt = 0.02);

// One benchmark sequence: a folder holding a TUM rgb.txt or a video file
// (video.mp4, .avi, .mkv, .mov), with groundtruth.txt, camera.yaml and
// optionally labels.txt.
struct Sequence {
  std::string name;     // the folder's name
  std::string dataset;  // what aie run reads: the folder or the video file
  std::string labels;   // labels.txt, "" when absent
};
// The sequences under `dir`, sorted by name; `only` (names) narrows them and
// throws std::runtime_error for a name that is not there.
std::vector<Sequence> find_sequences(const std::string& dir, const std::vector<std::string>& only = {});

// What one run gave (the figures of metrics.json the table shows).
struct RunFigures {
  bool initialized = false;
  double ate_mm = NAN;            // RMS over the largest map, Sim(3)
  double window_median_mm = NAN;  // median of the 5 s windows' RMS
  double window_max_mm = NAN;
  double scale_drift = NAN;
  double largest_map_pct = 0, any_map_pct = 0;
  int maps = 0;
  double init_s = NAN, fps = 0, peak_rss_mb = 0;
  LabelAccuracy labels;
};

// Median and range of one figure over a cell's runs (NaNs left out; all NaN
// gives count 0).
struct Spread {
  double median = NAN, min = NAN, max = NAN;
  int count = 0;
};
Spread spread(std::vector<double> values);

struct Cell {
  std::string sequence, mission;
  std::vector<RunFigures> runs;
};

struct Options {
  std::string sequences_dir;
  std::vector<std::string> only;  // sequence names; empty: all
  std::vector<std::string> missions = {"baseline", "default"};
  int runs = 5;
  int64_t max_frames = -1;
  bool deterministic = false;  // threaded by default, as a user runs
  std::string reference;       // results table; "" = <sequences_dir>/README.md when it exists
  std::string out_dir;         // runs/<sequence>__<mission>__<k>/, results.md, results.json
  std::vector<std::string> plugin_paths;
  bool quiet = false, progress = false;
};

struct Result {
  std::vector<Cell> cells;
  std::map<std::string, ReferenceRow> reference;
  std::string reference_path;
};

// Runs every mission over every sequence `runs` times. Every labels.txt and
// the reference table are read before the first run, so a bad one stops the
// benchmark before any time is spent. Throws what aie run throws for a bad
// mission or sequence, std::runtime_error for options that cannot run (no
// sequence, runs < 1) and for a bad labels.txt or --reference file.
Result run_benchmark(const Options& options);

// The table: one row per sequence and mission (median, min-max over the runs)
// and the reference's row under each sequence.
std::string markdown_table(const Result& result);
std::string to_json(const Result& result);

}  // namespace aie::benchmark
