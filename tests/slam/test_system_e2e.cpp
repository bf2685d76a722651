// End to end on the rendered room: initialisation, tracked fraction, ATE bound,
// determinism, the threaded mode and a sequence that never initialises.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "aie/slam/module/tracking.hpp"  // kWaitForMappingStep
#include "aie/slam/system.hpp"
#include "synthetic_scene.hpp"

namespace aie::slam {
namespace {

constexpr int kFrames = 120;  // 6 s at 20 fps, ~1.9 m of path

struct Sequence {
  std::vector<StampedPose> truth;
  std::vector<cv::Mat> images;
};

// The rendered room seen along a 1 m circle at 20 fps, one lap per period_s.
Sequence render_circle(int frames, double period_s) {
  Sequence s;
  test::SyntheticRoom room(8, 8, 3, 7);
  s.truth = test::circle_trajectory(frames, 20.0, 1.0, period_s);
  for (const auto& p : s.truth) s.images.push_back(room.render(test::test_camera(), p.T_world_cam));
  return s;
}

const Sequence& sequence() {
  static const Sequence seq = render_circle(kFrames, 20.0);
  return seq;
}

struct RunResult {
  std::vector<StampedPose> trajectory;
  Stats stats;
};

RunResult run(const Config& config, int frames) {
  System slam(test::test_camera(), config);
  const Sequence& seq = sequence();
  for (int i = 0; i < frames; ++i) slam.track(seq.images[i], seq.truth[i].timestamp);
  slam.shutdown();
  return {slam.trajectory(), slam.stats()};
}

double path_length(const std::vector<StampedPose>& poses) {
  double d = 0;
  for (size_t i = 1; i < poses.size(); ++i) d += (poses[i].T_world_cam.translation() - poses[i - 1].T_world_cam.translation()).norm();
  return d;
}

TEST(SystemEndToEnd, InitialisesTracksAndStaysAccurate) {
  Config config;
  config.deterministic = true;
  const RunResult r = run(config, kFrames);
  EXPECT_GE(r.stats.init_time_s, 0.0);
  EXPECT_LE(r.stats.init_time_s, 1.5);  // the first milestone
  EXPECT_EQ(r.stats.maps, 1);
  EXPECT_GE(r.stats.frames_tracked, static_cast<int>(0.95 * kFrames));
  EXPECT_GE(r.stats.keyframes, 5);
  EXPECT_GE(r.stats.map_points, 500);
  int matched = 0;
  const double ate = test::ate_rms_sim3(r.trajectory, sequence().truth, &matched);
  EXPECT_EQ(matched, r.stats.frames_tracked);
  EXPECT_LT(ate, 0.005 * path_length(sequence().truth)) << "ATE RMS " << ate << " m";
}

TEST(SystemEndToEnd, DeterministicModeGivesTheSameTrajectoryTwice) {
  Config config;
  config.deterministic = true;
  config.seed = 11;
  const RunResult a = run(config, 50), b = run(config, 50);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  ASSERT_GT(a.trajectory.size(), 30u);
  for (size_t i = 0; i < a.trajectory.size(); ++i) {
    EXPECT_EQ(a.trajectory[i].timestamp, b.trajectory[i].timestamp);
    EXPECT_TRUE(a.trajectory[i].T_world_cam.matrix() == b.trajectory[i].T_world_cam.matrix()) << "frame " << i;
  }
  EXPECT_EQ(a.stats.map_points, b.stats.map_points);
  EXPECT_EQ(a.stats.keyframes, b.stats.keyframes);
}

// The covered-view rule is for revisits: on a first pass (the room's 120
// frames see new ground all the way) it must change nothing. Applied to
// first passes too it made 34 keyframes here instead of 40 (and on the same
// room in bench_slam 28 instead of 40, 48% more ATE).
TEST(SystemEndToEnd, ACoveredViewRuleLeavesAFirstPassAlone) {
  Config with, without;
  with.deterministic = without.deterministic = true;
  without.keyframe_covered_ratio = 0;
  const RunResult a = run(with, kFrames), b = run(without, kFrames);
  EXPECT_EQ(a.stats.keyframes + a.stats.keyframes_culled, b.stats.keyframes + b.stats.keyframes_culled);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (size_t i = 0; i < a.trajectory.size(); ++i)
    ASSERT_TRUE(a.trajectory[i].T_world_cam.matrix() == b.trajectory[i].T_world_cam.matrix()) << "frame " << i;
}

std::string summary(const Stats& s) {
  return "maps " + std::to_string(s.maps) + ", keyframes " + std::to_string(s.keyframes) + ", points " +
         std::to_string(s.map_points) + ", tracked " + std::to_string(s.frames_tracked) + ", local BAs cut short " +
         std::to_string(s.local_ba_aborted);
}

TEST(SystemEndToEnd, ThreadedLocalMappingTracksToo) {
  Config config;
  config.threaded = true;
  const RunResult r = run(config, kFrames);
  EXPECT_GE(r.stats.frames_tracked, static_cast<int>(0.9 * kFrames)) << summary(r.stats);
  int matched = 0;
  const double ate = test::ate_rms_sim3(r.trajectory, sequence().truth, &matched);
  std::printf("threaded: ATE %.2f mm on a %.2f m path; %s\n", ate * 1000, path_length(sequence().truth),
              summary(r.stats).c_str());
  EXPECT_LT(ate, 0.01 * path_length(sequence().truth)) << summary(r.stats);
}

// A live camera's local mapping held busy at a known frame: it takes each
// keyframe that tracking inserted at frame f only once tracking is at frame f +
// busy_frames_after_keyframe + 1 (the first at which another keyframe may be
// inserted) and holds the map for it. Local mapping needs the map to finish,
// so that frame's keyframe decision sees it busy, on a fast machine as under
// a sanitizer: no timeout decides anything here.
class LocalMappingBusyAtTheNextKeyframe {
 public:
  struct Result {
    Stats stats;
    int keyframes = 0;          // inserted by tracking (not the two-view pair)
    int keyframes_on_busy = 0;  // of them, at the first allowed frame (local mapping busy)
    int mapping_waits = 0;      // times tracking waited for local mapping
    bool gate_broken = false;   // the step that marks tracking holding the map is gone
  };

  LocalMappingBusyAtTheNextKeyframe() {
    config_.threaded = true;
    config_.wait_for_local_mapping = false;  // recorded data never tracks on a busy local mapping
    config_.before_keyframe_job = [this] { hold_next_job(); };
  }

  Result run(int frames) {
    first_allowed_after_ = config_.busy_frames_after_keyframe + 1;
    System slam(test::test_camera(), config_);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      slam_ = &slam;
      map_holds_before_.assign(frames + 1, 0);
    }
    const Sequence& seq = sequence();
    Result r;
    int last_keyframe = -1;  // frame of the last keyframe tracking inserted
    bool previous_started_tracked = false, tracked = false;
    for (int i = 0; i < frames; ++i) {
      const int holds = map_holds(slam);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        // A frame that starts tracked takes the map once: else the gate cannot see it.
        if (previous_started_tracked && holds != map_holds_before_[i - 1] + 1) gate_broken_ = true;
        map_holds_before_[i] = holds;
        started_ = i;
      }
      cv_.notify_all();
      const TrackResult t = slam.track(seq.images[i], seq.truth[i].timestamp);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        returned_ = i;
        if (t.initialized_now) {
          keyframe_frames_.insert(keyframe_frames_.end(), {-1, -1});  // the pair: not held
          last_keyframe = -1;
        } else if (t.new_keyframe) {
          keyframe_frames_.push_back(i);
          ++r.keyframes;
          if (last_keyframe >= 0 && i == last_keyframe + first_allowed_after_) ++r.keyframes_on_busy;
          last_keyframe = i;
        }
      }
      cv_.notify_all();
      previous_started_tracked = tracked;
      tracked = t.state == TrackingState::Ok;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    slam.shutdown();
    r.stats = slam.stats();
    if (auto it = r.stats.step_times_ms.find(kWaitForMappingStep); it != r.stats.step_times_ms.end())
      r.mapping_waits = it->second.second;
    r.gate_broken = gate_broken_;
    return r;
  }

 private:
  // Tracking's acquisitions of the map so far (one per frame it starts tracked).
  static int map_holds(const System& slam) {
    const auto steps = slam.stats().step_times_ms;
    const auto it = steps.find("track_wait_for_map_lock");
    return it == steps.end() ? 0 : it->second.second;
  }

  // Runs on the local mapping thread before each keyframe job, in queue order.
  void hold_next_job() {
    std::unique_lock<std::mutex> lock(mutex_);
    const size_t job = jobs_++;
    cv_.wait(lock, [&] { return done_ || job < keyframe_frames_.size(); });
    if (done_ || keyframe_frames_[job] < 0) return;
    const int frame = keyframe_frames_[job] + first_allowed_after_;
    cv_.wait(lock, [&] { return done_ || started_ >= frame; });
    // Until tracking holds the map for that frame, or tracked it without (a lost track).
    while (!done_ && !gate_broken_ && returned_ < frame) {
      const int before = map_holds_before_[frame];
      const System& slam = *slam_;
      lock.unlock();
      const bool held = map_holds(slam) > before;
      if (!held) std::this_thread::sleep_for(std::chrono::microseconds(200));
      lock.lock();
      if (held) break;
    }
  }

  Config config_;
  int first_allowed_after_ = 0;
  std::mutex mutex_;
  std::condition_variable cv_;
  const System* slam_ = nullptr;
  std::vector<int> keyframe_frames_;  // per keyframe job, in queue order: its frame (-1: not held)
  std::vector<int> map_holds_before_;  // per frame: map_holds() when it started
  size_t jobs_ = 0;
  int started_ = -1, returned_ = -1;
  bool done_ = false, gate_broken_ = false;
};

constexpr int kBusyMappingFrames = 60;

std::string summary(const LocalMappingBusyAtTheNextKeyframe::Result& r) {
  return summary(r.stats) + ", keyframes inserted " + std::to_string(r.keyframes) + ", of them with local mapping busy " +
         std::to_string(r.keyframes_on_busy) + ", waits " + std::to_string(r.mapping_waits);
}

// Recorded data: no frame is tracked before local mapping has finished the
// keyframes before it, and keyframes are paced by frames, so the threaded run
// makes the synchronous run's decisions and gives its trajectory, on a fast
// machine as on a slow one (here: local mapping slowed by 0, then 30 ms a
// keyframe). Paced by an idle local mapping instead, a fast machine made a
// keyframe of nearly every frame (docs/design/0006).
TEST(SystemEndToEnd, OnRecordedDataThreadedMappingGivesTheSynchronousTrajectory) {
  Config synchronous;
  synchronous.threaded = false;
  synchronous.loop_closing = false;  // a thread of its own in both modes: the comparison is of local mapping
  const RunResult sync = run(synchronous, kFrames);
  ASSERT_GE(sync.stats.frames_tracked, static_cast<int>(0.9 * kFrames)) << summary(sync.stats);
  for (const int slow_ms : {0, 30}) {
    Config threaded = synchronous;
    threaded.threaded = true;
    if (slow_ms > 0)
      threaded.before_keyframe_job = [slow_ms] { std::this_thread::sleep_for(std::chrono::milliseconds(slow_ms)); };
    const RunResult r = run(threaded, kFrames);
    EXPECT_EQ(r.stats.keyframes, sync.stats.keyframes) << "slowed " << slow_ms << " ms: " << summary(r.stats);
    EXPECT_EQ(r.stats.local_ba_aborted, 0) << summary(r.stats);
    ASSERT_EQ(r.trajectory.size(), sync.trajectory.size()) << "slowed " << slow_ms << " ms";
    for (size_t i = 0; i < r.trajectory.size(); ++i) {
      ASSERT_EQ(r.trajectory[i].timestamp, sync.trajectory[i].timestamp);
      ASSERT_TRUE(r.trajectory[i].T_world_cam.matrix() == sync.trajectory[i].T_world_cam.matrix())
          << "slowed " << slow_ms << " ms, frame " << i;
    }
    if (slow_ms > 0) {
      EXPECT_GT(r.stats.mapping_wait_s, 0.0) << summary(r.stats);
    }
  }
}

// A live camera (wait_for_local_mapping off) never stalls: the keyframe
// wanted while local mapping is busy is put off to a later frame.
TEST(SystemEndToEnd, ALiveCameraPutsOffTheKeyframeWhileLocalMappingIsBusy) {
  const auto r = LocalMappingBusyAtTheNextKeyframe().run(kBusyMappingFrames);
  ASSERT_FALSE(r.gate_broken) << "tracking no longer records track_wait_for_map_lock: the test cannot hold local mapping";
  EXPECT_EQ(r.keyframes_on_busy, 0) << summary(r);
  EXPECT_EQ(r.mapping_waits, 0) << summary(r);
  EXPECT_EQ(r.stats.mapping_wait_s, 0.0) << summary(r);
  EXPECT_GT(r.keyframes, 0) << summary(r);  // put off, not dropped
}

// A lap and a third of a faster circle (10 s a lap): the last third revisits
// the start. Map points made during the revisit, and the ATE, with and
// without the revisit search (Config::revisit_keyframes).
constexpr int kLapFrames = 200;
constexpr int kRevisitFrames = 70;

struct RevisitRun {
  int points_after_lap = 0, points_at_end = 0, keyframes_after_lap = 0, keyframes_at_end = 0, maps = 0,
      frames_tracked = 0;
  double ate = 0;
  std::string text() const {
    return "points after the lap " + std::to_string(points_after_lap) + ", at the end " + std::to_string(points_at_end) +
           ", keyframes made after the lap " + std::to_string(keyframes_after_lap) + ", at the end " +
           std::to_string(keyframes_at_end) + ", maps " + std::to_string(maps) + ", tracked " +
           std::to_string(frames_tracked) + ", ATE " + std::to_string(ate * 1000) + " mm";
  }
};

// Keyframes made so far, culled ones included: each cost a local mapping job.
int keyframes_made(const Stats& s) { return s.keyframes + s.keyframes_culled; }

// Runs once per setting (two tests share the default run).
const RevisitRun& run_lap_and_revisit(int revisit_keyframes, double covered_ratio,
                                      int final_ba_iterations = Config{}.final_ba_iterations) {
  static std::map<std::tuple<int, double, int>, RevisitRun> runs;
  const auto key = std::make_tuple(revisit_keyframes, covered_ratio, final_ba_iterations);
  if (auto it = runs.find(key); it != runs.end()) return it->second;
  static const Sequence seq = render_circle(kLapFrames + kRevisitFrames, kLapFrames / 20.0);
  Config config;
  config.deterministic = true;
  config.revisit_keyframes = revisit_keyframes;
  config.keyframe_covered_ratio = covered_ratio;
  config.final_ba_iterations = final_ba_iterations;
  // Loop closing fuses a revisit's duplicate points too (its own tests are in
  // test_loop_closing_e2e): these runs measure the revisit search and the
  // covered-view rule alone.
  config.loop_closing = false;
  System slam(test::test_camera(), config);
  RevisitRun r;
  for (size_t i = 0; i < seq.images.size(); ++i) {
    slam.track(seq.images[i], seq.truth[i].timestamp);
    if (i + 1 == kLapFrames) {
      r.points_after_lap = slam.stats().map_points;
      r.keyframes_after_lap = keyframes_made(slam.stats());
    }
  }
  slam.shutdown();
  const Stats s = slam.stats();
  r.points_at_end = s.map_points;
  r.keyframes_at_end = keyframes_made(s);
  r.maps = s.maps;
  r.frames_tracked = s.frames_tracked;
  int matched = 0;
  r.ate = test::ate_rms_sim3(slam.trajectory(), seq.truth, &matched);
  return runs[key] = r;
}

void expect_whole_run(const RevisitRun& r) {
  ASSERT_EQ(r.maps, 1) << r.text();
  ASSERT_GE(r.frames_tracked, static_cast<int>(0.95 * (kLapFrames + kRevisitFrames))) << r.text();
}

// Back at the start the keyframes of the first lap join the local map again:
// their points are re-observed instead of the place being mapped anew. Without
// the search (the control run) the revisit adds as many points as new ground.
TEST(SystemEndToEnd, ARevisitedPlaceReusesItsMapPoints) {
  const Config defaults;
  const RevisitRun& with = run_lap_and_revisit(defaults.revisit_keyframes, defaults.keyframe_covered_ratio);
  const RevisitRun& without = run_lap_and_revisit(0, defaults.keyframe_covered_ratio);
  expect_whole_run(with);
  expect_whole_run(without);
  std::printf("revisit search: %s\nwithout it:     %s\n", with.text().c_str(), without.text().c_str());
  const int grew_with = with.points_at_end - with.points_after_lap;
  const int grew_without = without.points_at_end - without.points_after_lap;
  EXPECT_GT(grew_without, 0) << without.text();
  EXPECT_LT(grew_with, grew_without / 2) << "with: " << with.text() << "; without: " << without.text();
  EXPECT_LE(with.ate, without.ate * 1.1) << "with: " << with.text() << "; without: " << without.text();
}

// On the revisit the frames see points that first-lap keyframes already hold:
// a keyframe there would be culled as redundant, so none is made
// (Config::keyframe_covered_ratio), and the accuracy stays.
TEST(SystemEndToEnd, ACoveredViewMakesNoKeyframe) {
  const Config defaults;
  const RevisitRun& skip = run_lap_and_revisit(defaults.revisit_keyframes, defaults.keyframe_covered_ratio);
  const RevisitRun& make = run_lap_and_revisit(defaults.revisit_keyframes, 0.0);
  expect_whole_run(skip);
  expect_whole_run(make);
  std::printf("covered views skipped: %s\nkeyframes made:        %s\n", skip.text().c_str(), make.text().c_str());
  // The first lap sees new ground all the way: the rule changes (almost) nothing there.
  EXPECT_NEAR(skip.keyframes_after_lap, make.keyframes_after_lap, 0.1 * make.keyframes_after_lap);
  const int revisit_skip = skip.keyframes_at_end - skip.keyframes_after_lap;
  const int revisit_make = make.keyframes_at_end - make.keyframes_after_lap;
  EXPECT_LT(revisit_skip, 0.7 * revisit_make) << "skip: " << skip.text() << "; make: " << make.text();
  EXPECT_LE(skip.ate, make.ate * 1.1) << "skip: " << skip.text() << "; make: " << make.text();
}

// After the revisit the map holds one lap's drift and the points that tie
// its end to its start: a BA over the whole map at shutdown spreads that
// drift, and the trajectory, expressed through its keyframes, follows.
TEST(SystemEndToEnd, AFinalBundleAdjustmentLowersTheRevisitsError) {
  const Config defaults;
  ASSERT_GT(defaults.final_ba_iterations, 0);
  const RevisitRun& refined = run_lap_and_revisit(defaults.revisit_keyframes, defaults.keyframe_covered_ratio);
  const RevisitRun& left = run_lap_and_revisit(defaults.revisit_keyframes, defaults.keyframe_covered_ratio, 0);
  expect_whole_run(refined);
  expect_whole_run(left);
  std::printf("final BA: %s\nnone:     %s\n", refined.text().c_str(), left.text().c_str());
  // Same run up to shutdown: the BA moves poses, it adds or removes nothing.
  EXPECT_EQ(refined.keyframes_at_end, left.keyframes_at_end);
  EXPECT_EQ(refined.frames_tracked, left.frames_tracked);
  // Measured: 10.4 against 11.9 mm (0.88x); a BA that does nothing gives 1.0x.
  EXPECT_LT(refined.ate, 0.95 * left.ate) << "final BA: " << refined.text() << "; none: " << left.text();
}

// A map over final_ba_max_keyframes is left as local mapping made it, and
// the skip is reported: the same trajectory as with no final BA.
TEST(SystemEndToEnd, AMapOverTheFinalBaBoundSkipsItAndSaysSo) {
  Config capped, none;
  capped.deterministic = none.deterministic = true;
  capped.final_ba_max_keyframes = 5;
  none.final_ba_iterations = 0;
  const RunResult a = run(capped, 60), b = run(none, 60);
  ASSERT_GT(a.stats.keyframes, 5);
  EXPECT_EQ(a.stats.final_ba_skipped_maps, 1);
  EXPECT_EQ(b.stats.final_ba_skipped_maps, 0);
  EXPECT_EQ(a.stats.step_times_ms.count("final_ba"), 1u);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (size_t i = 0; i < a.trajectory.size(); ++i)
    ASSERT_TRUE(a.trajectory[i].T_world_cam.matrix() == b.trajectory[i].T_world_cam.matrix()) << "frame " << i;
}

// A vehicle that hovers for 4 s before it moves: every two-view attempt fails
// for parallax and the initialiser replaces its first frame each second.
// Once the loop has started the map, the hovering frames are tracked
// backwards from its first keyframe, at most 2 s back (the frames kept for
// it cost memory), and come out where that keyframe is; ORB-SLAM3's rule
// (off) poses none of them.
TEST(SystemEndToEnd, AHoveringStartIsTrackedBackTwoSecondsAtMost) {
  constexpr int kHover = 80, kMove = 40;
  auto run_hover = [&](bool pose_before) {
    Config config;
    config.deterministic = true;
    config.pose_frames_before_init = pose_before;
    System slam(test::test_camera(), config);
    const Sequence& seq = sequence();
    for (int i = 0; i < kHover; ++i) slam.track(seq.images[0], 0.05 * i);
    for (int i = 0; i < kMove; ++i) slam.track(seq.images[i], 0.05 * (kHover + i));
    slam.shutdown();
    return RunResult{slam.trajectory(), slam.stats()};
  };
  const RunResult on = run_hover(true), off = run_hover(false);
  ASSERT_GT(on.stats.init_time_s, 0.05 * kHover) << "it started while hovering";
  EXPECT_EQ(on.stats.init_time_s, off.stats.init_time_s);
  EXPECT_EQ(off.stats.frames_posed_after_init, 0);
  EXPECT_EQ(on.stats.frames_tracked, off.stats.frames_tracked + on.stats.frames_posed_after_init);
  // The first keyframe is at most init_max_window_s (1 s) before the frame
  // that started the map, and the walk goes 2 s further back at most.
  const double hover_end = 0.05 * (kHover - 1);
  std::vector<Eigen::Vector3d> hovering;
  for (const auto& p : on.trajectory) {
    EXPECT_GE(p.timestamp, on.stats.init_time_s - 3.0 - 1e-9);
    if (p.timestamp <= hover_end + 1e-9) hovering.push_back(p.T_world_cam.translation());
  }
  ASSERT_GE(hovering.size(), 20u) << "the walk back through the hovering frames stopped early";
  // One place: every hovering pose within 1% of the moving part's path of the first.
  const double path = path_length(off.trajectory);
  ASSERT_GT(path, 0.0);
  for (const auto& c : hovering) EXPECT_LT((c - hovering.front()).norm(), 0.01 * path);
  std::printf("hover: init %.2f s, %zu hovering frames posed of %d, spread bound %.4f\n", on.stats.init_time_s,
              hovering.size(), on.stats.frames_posed_after_init, 0.01 * path);
}

TEST(SystemEndToEnd, ASequenceThatNeverInitialisesEndsWithAReport) {
  System slam(test::test_camera(), Config{});
  const cv::Mat blank(480, 640, CV_8U, cv::Scalar(90));
  for (int i = 0; i < 10; ++i) {
    const TrackResult r = slam.track(blank, 0.05 * i);
    EXPECT_EQ(r.state, TrackingState::NotInitialized);
    EXPECT_FALSE(r.has_pose);
  }
  slam.shutdown();
  const Stats s = slam.stats();
  EXPECT_EQ(s.init_time_s, -1.0);
  EXPECT_EQ(s.frames_tracked, 0);
  EXPECT_EQ(s.init_failures.at("too_few_features"), 10);
  EXPECT_TRUE(slam.trajectory().empty());
}

TEST(SystemEndToEnd, BadInputIsRefusedClearly) {
  System slam(test::test_camera(), Config{});
  EXPECT_THROW(slam.track(cv::Mat(), 0.0), std::invalid_argument);
  EXPECT_THROW(slam.track(cv::Mat(240, 320, CV_8U), 0.0), std::invalid_argument);
  EXPECT_NO_THROW(slam.track(sequence().images[0], 1.0));
  EXPECT_THROW(slam.track(sequence().images[1], 1.0), std::invalid_argument);  // time must increase
  Config bad;
  bad.features = 5;
  EXPECT_THROW(System(test::test_camera(), bad), std::invalid_argument);
  // Each bad value is refused with a message that names its field.
  const std::vector<std::pair<std::string, std::function<void(Config&)>>> bad_values = {
      {"busy_frames_after_keyframe", [](Config& c) { c.busy_frames_after_keyframe = -1; }},  // would wrap to "never"
      {"keyframe_covered_ratio", [](Config& c) { c.keyframe_covered_ratio = 1.5; }},
      {"final_ba_iterations", [](Config& c) { c.final_ba_iterations = -1; }},
      {"final_ba_max_keyframes", [](Config& c) { c.final_ba_max_keyframes = 0; }},
      {"revisit_keyframes", [](Config& c) { c.revisit_keyframes = -1; }},
      {"revisit_distance", [](Config& c) { c.revisit_distance = 0; }},
      {"revisit_max_angle_deg", [](Config& c) { c.revisit_max_angle_deg = 90; }},
      {"init_min_parallax_deg", [](Config& c) { c.init_min_parallax_deg = 0; }},
      {"init_min_parallax_deg_enhanced", [](Config& c) { c.init_min_parallax_deg_enhanced = -1; }},
      {"init_min_parallax_deg_enhanced", [](Config& c) { c.init_min_parallax_deg_enhanced = std::nan(""); }},
      {"coarse_start_parallax_power", [](Config& c) { c.coarse_start_parallax_power = -1; }},
      {"coarse_start_parallax_power", [](Config& c) { c.coarse_start_parallax_power = std::nan(""); }},
  };
  for (const auto& [field, set] : bad_values) {
    Config c;
    set(c);
    try {
      System(test::test_camera(), c);
      ADD_FAILURE() << "a bad " << field << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace aie::slam
