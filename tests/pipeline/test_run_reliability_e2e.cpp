// How aie run ends when it does not simply finish: stopped by a signal, a
// fatal bad frame, a failed write, an output folder in use, a plugin that
// always fails, no readable frame, no map. Each leaves the files it had, a
// metrics.json that says how it ended, and an exit code a script can test.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "aie/eval/trajectory.hpp"
#include "aie/pipeline/run.hpp"
#include "output_files.hpp"
#include "run_support.hpp"

namespace fs = boost::filesystem;
using aie::pipeline::ExitStatus;
using aie::pipeline::RunError;
using aie::pipeline::RunOptions;
using aie::test::slurp;
using Json = nlohmann::json;

namespace {

fs::path work_dir() {
  static const aie::test::WorkDir dir("aie-run-reliability");
  return dir.path;
}

// A normal-water loop, rendered once: long enough that a signal sent after
// its first frames arrives well before its end.
const fs::path& long_sequence() {
  static const fs::path seq = aie::test::simulated(work_dir() / "long", "normal", 240, 5);
  return seq;
}

Json metrics_of(const fs::path& out) { return Json::parse(slurp(out / "metrics.json")); }

// Rows of frames.csv without its header.
int csv_rows(const fs::path& path) {
  std::ifstream f(path.string());
  int lines = 0;
  for (std::string line; std::getline(f, line);) ++lines;
  return lines > 0 ? lines - 1 : 0;
}

RunOptions options(const fs::path& dataset, const std::string& out, const std::string& mission = "baseline") {
  return aie::test::deterministic_run(dataset, work_dir() / out, mission, {AIE_PLUGIN_DIR, AIE_PIPELINE_FIXTURE_DIR});
}

// The RunError that run(o) throws; fails the test when it returns.
RunError run_error(const RunOptions& o) {
  try {
    aie::pipeline::run(o);
  } catch (const RunError& e) {
    return e;
  }
  ADD_FAILURE() << "the run into " << o.out_dir << " returned";
  return RunError(ExitStatus::ok, "");
}

std::string write_mission(const std::string& name, const std::string& text) {
  const fs::path path = work_dir() / (name + ".pbtxt");
  std::ofstream(path.string()) << "name: \"" << name << "\"\n" << text;
  return path.string();
}

// A real `aie run` process, its stdout and stderr into files beside `out`.
struct AieRun {
  pid_t pid = -1;
  fs::path out, err_file;
  explicit AieRun(const fs::path& dataset, const fs::path& out_dir, std::vector<std::string> extra = {})
      : out(out_dir), err_file(out_dir.string() + ".stderr") {
    std::vector<std::string> args = {AIE_EXE, "run", "--mission", "baseline", "--dataset", dataset.string(),
                                     "--out", out.string(), "--deterministic"};
    args.insert(args.end(), extra.begin(), extra.end());
    pid = aie::test::spawn(args, out.string() + ".stdout", err_file.string());
  }
  // The raw waitpid status.
  int wait() const {
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
  }
  std::string stderr_text() const { return slurp(err_file); }
};

// Waits (at most a minute) until frames.csv has `rows` rows.
bool wait_for_rows(const fs::path& csv, int rows) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(1);
  while (std::chrono::steady_clock::now() < deadline) {
    if (csv_rows(csv) >= rows) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// Sends `signal` to a real run after its first 60 frames and checks what it leaves.
void expect_a_clean_stop(int signal, int exit_code, const std::string& reason) {
  const fs::path out = work_dir() / ("stopped_by_" + reason);
  AieRun run(long_sequence(), out);
  ASSERT_TRUE(wait_for_rows(out / "frames.csv", 60)) << run.stderr_text();
  // The trajectory is on disk before the run ends (checkpointed every second).
  ::kill(run.pid, signal);
  const int status = run.wait();
  ASSERT_TRUE(WIFEXITED(status)) << "ended by signal " << WTERMSIG(status) << "\n" << run.stderr_text();
  EXPECT_EQ(WEXITSTATUS(status), exit_code) << run.stderr_text();
  EXPECT_NE(run.stderr_text().find("writing what the run has"), std::string::npos) << run.stderr_text();

  const Json m = metrics_of(out);
  EXPECT_EQ(m.value("completed", true), false) << m;
  EXPECT_EQ(m.value("stop_reason", ""), reason) << m;
  EXPECT_EQ(m.value("exit_status", ""), reason) << m;
  EXPECT_EQ(m.value("exit_code", -1), exit_code) << m;
  const int frames = m.value("frames_total", -1);
  EXPECT_GE(frames, 60) << m;
  EXPECT_LT(frames, 240) << m;
  // Every frame that went through has its row, and the tracked ones their pose.
  EXPECT_EQ(csv_rows(out / "frames.csv"), frames);
  const auto traj = aie::eval::read_tum((out / "trajectory.txt").string());
  EXPECT_GE(static_cast<int>(traj.size()), m.value("frames_tracked", 0)) << m;
  EXPECT_GT(traj.size(), 20u);
  for (const char* f : {"keyframes.txt", "map.ply"}) EXPECT_TRUE(fs::exists(out / f)) << f;
}

}  // namespace

TEST(RunReliability, SigintStopsARealRunThatKeepsWhatItHasAndExits130) {
  expect_a_clean_stop(SIGINT, 130, "interrupted");
}

TEST(RunReliability, SigtermStopsARealRunThatKeepsWhatItHasAndExits143) {
  expect_a_clean_stop(SIGTERM, 143, "terminated");
}

// Before the run ends, frames.csv has its rows and trajectory.txt the poses
// of the last checkpoint, so that even a run killed outright leaves its track.
TEST(RunReliability, TheTrajectoryIsCheckpointedAsTheRunGoes) {
  const fs::path out = work_dir() / "killed";
  AieRun run(long_sequence(), out, {"--checkpoint-every", "0"});
  ASSERT_TRUE(wait_for_rows(out / "frames.csv", 60)) << run.stderr_text();
  ::kill(run.pid, SIGKILL);
  run.wait();
  EXPECT_FALSE(fs::exists(out / "metrics.json"));
  const int rows = csv_rows(out / "frames.csv");
  EXPECT_GE(rows, 60);
  // With a checkpoint after every frame, each row's frame is in the file (the
  // tracked ones), and the file is whole: it parses.
  const auto traj = aie::eval::read_tum((out / "trajectory.txt").string());
  EXPECT_GT(traj.size(), 20u);
  EXPECT_LE(static_cast<int>(traj.size()), rows + 1);
}

// A full disk under metrics.json: the run says so, naming the file, and exits
// with the output error, whatever it wrote before.
TEST(RunReliability, AFailedWriteIsAnOutputErrorThatNamesTheFile) {
  struct stat st {};
  if (::stat("/dev/full", &st) != 0) GTEST_SKIP() << "no /dev/full here";
  const fs::path out = work_dir() / "full_disk";
  fs::create_directories(out);
  fs::create_symlink("/dev/full", out / "metrics.json");
  AieRun run(long_sequence(), out, {"--max-frames", "20"});
  const int status = run.wait();
  ASSERT_TRUE(WIFEXITED(status)) << run.stderr_text();
  EXPECT_EQ(WEXITSTATUS(status), 6) << run.stderr_text();
  EXPECT_NE(run.stderr_text().find((out / "metrics.json").string() + ": cannot write: No space left on device"),
            std::string::npos)
      << run.stderr_text();
  EXPECT_EQ(csv_rows(out / "frames.csv"), 20);
  EXPECT_TRUE(fs::exists(out / "trajectory.txt"));
}

TEST(RunReliability, ACompletedRunSaysSoInMetrics) {
  auto o = options(long_sequence(), "complete");
  o.max_frames = 40;
  const auto s = aie::pipeline::run(o);
  EXPECT_EQ(s.status, ExitStatus::ok);
  const Json m = metrics_of(o.out_dir);
  EXPECT_EQ(m.value("completed", false), true) << m;
  EXPECT_EQ(m.value("stop_reason", ""), "max_frames") << m;
  EXPECT_EQ(m.value("exit_code", -1), 0) << m;
  EXPECT_EQ(m.value("exit_status", ""), "ok") << m;
  EXPECT_FALSE(m.contains("error")) << m;
}

// A second run into an --out that a run holds is refused before it writes
// anything; --force lets it in.
TEST(RunReliability, ASecondRunIntoTheSameOutIsRefusedUnlessForced) {
  auto o = options(long_sequence(), "held");
  o.max_frames = 5;
  fs::create_directories(o.out_dir);
  const aie::pipeline::OutputFolderLock first(o.out_dir, false);
  const RunError e = run_error(o);
  EXPECT_EQ(e.status, ExitStatus::output_error);
  EXPECT_NE(std::string(e.what()).find("another run is writing into this folder"), std::string::npos) << e.what();
  EXPECT_FALSE(fs::exists(fs::path(o.out_dir) / "frames.csv"));
  o.force = true;
  EXPECT_EQ(aie::pipeline::run(o).status, ExitStatus::ok);
  EXPECT_EQ(csv_rows(fs::path(o.out_dir) / "frames.csv"), 5);
}

// --fail-on-bad-frame: the run stops at the corrupt frame, and what it did
// before is written and said to be incomplete.
TEST(RunReliability, AFatalBadFrameStopsTheRunWithItsOutputs) {
  const fs::path seq = work_dir() / "corrupt";
  fs::create_directories(seq / "rgb");
  for (const char* f : {"rgb.txt", "camera.yaml", "groundtruth.txt"}) fs::copy_file(long_sequence() / f, seq / f);
  for (fs::directory_iterator it(long_sequence() / "rgb"), end; it != end; ++it)
    fs::copy_file(it->path(), seq / "rgb" / it->path().filename());
  std::ofstream((seq / "rgb" / "000040.png").string(), std::ios::trunc) << "not a png";
  auto o = options(seq, "corrupt_run");
  o.skip_bad_frames = false;
  const RunError e = run_error(o);
  EXPECT_EQ(e.status, ExitStatus::bad_input);
  EXPECT_NE(std::string(e.what()).find("000040.png"), std::string::npos) << e.what();
  ASSERT_TRUE(e.has_summary);
  const Json m = metrics_of(o.out_dir);
  EXPECT_EQ(m.value("completed", true), false) << m;
  EXPECT_EQ(m.value("stop_reason", ""), "bad_frame") << m;
  EXPECT_EQ(m.value("exit_code", -1), 3) << m;
  EXPECT_NE(m.value("error", "").find("000040.png"), std::string::npos) << m;
  EXPECT_EQ(csv_rows(fs::path(o.out_dir) / "frames.csv"), 40);
  const auto traj = aie::eval::read_tum((fs::path(o.out_dir) / "trajectory.txt").string());
  ASSERT_GT(traj.size(), 10u);
  EXPECT_LT(traj.poses.back().timestamp, 40 * 0.05);
}

// An enhancer that fails on every frame leaves the SLAM the raw frames: the
// run ends, but not as a success; under --strict the first failure stops it.
TEST(RunReliability, EveryEnhancementFailedIsAPluginFailure) {
  const std::string mission = write_mission(
      "always_fails", "enhancers { plugin: \"always_fails\" }\nfixed_plan { stages { step { plugin: \"always_fails\" } } }\n");
  auto o = options(long_sequence(), "always_fails_run", mission);
  o.max_frames = 30;
  const auto s = aie::pipeline::run(o);
  EXPECT_EQ(s.status, ExitStatus::plugin_failure);
  EXPECT_EQ(s.enhancement_failures, 30);
  const Json m = metrics_of(o.out_dir);
  EXPECT_EQ(m.value("completed", false), true) << m;
  EXPECT_EQ(m.value("exit_code", -1), 5) << m;
  EXPECT_EQ(m.value("exit_status", ""), "plugin_failure") << m;

  o.strict_plugins = true;
  o.out_dir = (work_dir() / "always_fails_strict").string();
  const RunError e = run_error(o);
  EXPECT_EQ(e.status, ExitStatus::plugin_failure);
  EXPECT_NE(std::string(e.what()).find("frame 0 ("), std::string::npos) << e.what();
  EXPECT_EQ(metrics_of(o.out_dir).value("stop_reason", ""), "plugin_failure");
}

// Every frame missing: nothing went through, so there is no result at all.
TEST(RunReliability, NoReadableFrameIsBadInput) {
  const fs::path seq = work_dir() / "missing_frames";
  fs::create_directories(seq);
  fs::copy_file(long_sequence() / "camera.yaml", seq / "camera.yaml");
  std::ofstream((seq / "rgb.txt").string()) << "0.0 rgb/a.png\n0.05 rgb/b.png\n0.1 rgb/c.png\n";
  const RunError e = run_error(options(seq, "missing_frames_run"));
  EXPECT_EQ(e.status, ExitStatus::bad_input);
  EXPECT_NE(std::string(e.what()).find("no frame could be read (3 skipped; the first, frame 0"), std::string::npos)
      << e.what();
}

// Frames that never give a map: the run goes to its end but exits 4.
TEST(RunReliability, ASequenceThatNeverInitialisesIsNotASuccess) {
  const fs::path seq = work_dir() / "blank";
  fs::create_directories(seq / "rgb");
  fs::copy_file(long_sequence() / "camera.yaml", seq / "camera.yaml");
  std::ofstream list((seq / "rgb.txt").string());
  for (int i = 0; i < 10; ++i) {
    const std::string name = "rgb/" + std::to_string(i) + ".png";
    cv::imwrite((seq / name).string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 110, 40)));
    list << i * 0.05 << ' ' << name << '\n';
  }
  list.close();
  auto o = options(seq, "blank_run");
  const auto s = aie::pipeline::run(o);
  EXPECT_EQ(s.status, ExitStatus::never_initialised);
  EXPECT_EQ(aie::pipeline::exit_code(s.status), 4);
  EXPECT_EQ(metrics_of(o.out_dir).value("exit_status", ""), "never_initialised");
}

// outputs { }: a key set false drops its file, enhanced_images writes the
// frames the SLAM got; metrics.json is always there.
TEST(RunReliability, TheMissionsOutputsBlockChoosesTheFiles) {
  const std::string mission =
      write_mission("outputs", "enhancers { plugin: \"clahe_sub\" }\nfixed_plan { stages { step { plugin: "
                               "\"clahe_sub\" } } }\noutputs { map: false frames_csv: false enhanced_images: true }\n");
  auto o = options(long_sequence(), "outputs_run", mission);
  o.max_frames = 4;
  const auto s = aie::pipeline::run(o);
  const fs::path out(o.out_dir);
  EXPECT_FALSE(fs::exists(out / "map.ply"));
  EXPECT_FALSE(fs::exists(out / "frames.csv"));
  for (const char* f : {"trajectory.txt", "keyframes.txt", "metrics.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  for (int i = 0; i < 4; ++i) {
    const cv::Mat img = cv::imread((out / "enhanced" / ("00000" + std::to_string(i) + ".png")).string());
    EXPECT_EQ(img.size(), cv::Size(640, 480)) << i;
  }
  EXPECT_EQ(s.files_written, (std::vector<std::string>{"trajectory.txt", "keyframes.txt", "metrics.json"}));

  // An empty outputs { } keeps every default.
  const std::string defaults = write_mission("outputs_default", "outputs { }\n");
  auto d = options(long_sequence(), "outputs_default_run", defaults);
  d.max_frames = 4;
  aie::pipeline::run(d);
  for (const char* f : {"trajectory.txt", "map.ply", "frames.csv"})
    EXPECT_TRUE(fs::exists(fs::path(d.out_dir) / f)) << f;
  EXPECT_FALSE(fs::exists(fs::path(d.out_dir) / "enhanced"));
}
