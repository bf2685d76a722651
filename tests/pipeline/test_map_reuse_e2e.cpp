// Map reuse through a real `aie`: run 1 maps a simulated loop in clear water
// and saves its atlas (--save-map); run 2 goes over the same scene and
// trajectory (the simulator's scene and path depend on the seed only) in
// darker water, starting in that atlas with --load-map --localize. Run 2
// relocalises within its first second, makes no keyframe, and its
// trajectory, in run 1's map frame (run 1's Sim(3) alignment to the truth
// applied as it is, no alignment of its own), is within 1.5x run 1's ATE.
// A map file that is not one, or is of another camera, is refused with
// exit 3 and the file named.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "aie/eval/evaluate.hpp"
#include "aie/eval/trajectory.hpp"
#include "run_support.hpp"

namespace {

namespace fs = boost::filesystem;
using aie::test::run_process;
using aie::test::slurp;

constexpr int kFrames = 400;
constexpr uint64_t kSeed = 3;

struct Sequences {
  aie::test::WorkDir dir{"aie-map-reuse"};
  fs::path clear, dark;
  Sequences() {
    clear = aie::test::simulated(dir.path / "clear", "normal", kFrames, kSeed);
    dark = aie::test::simulated(dir.path / "dark", "lowlight_A", kFrames, kSeed);
  }
};

const Sequences& sequences() {
  static Sequences s;
  return s;
}

aie::test::ProcessResult aie_run(const std::vector<std::string>& extra, const fs::path& dataset, const fs::path& out) {
  std::vector<std::string> args = {AIE_EXE, "run", "--mission", "baseline", "--dataset", dataset.string(),
                                   "--out", out.string(), "--deterministic", "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return run_process(args, out.string());
}

nlohmann::json metrics(const fs::path& out) { return nlohmann::json::parse(slurp(out / "metrics.json")); }

// `estimate` moved by `alignment` (a Sim(3) as a 4x4 matrix), then its error
// against `truth` without an alignment of its own.
double ate_in_frame(aie::eval::Trajectory estimate, const Eigen::Matrix4d& alignment,
                    const aie::eval::Trajectory& truth) {
  for (auto& p : estimate.poses) p.t = (alignment * p.t.homogeneous()).head<3>();
  aie::eval::EvalOptions o;
  o.align = aie::eval::Alignment::none;
  return aie::eval::evaluate(estimate, truth, o).ate.rms;
}

TEST(MapReuse, ALoadedMapLocalisesARunInOtherWaterWithoutNewKeyframes) {
  const Sequences& s = sequences();
  const fs::path run1 = s.dir.path / "run1", run2 = s.dir.path / "run2";
  const std::string map_file = (s.dir.path / "clear.aiemap").string();
  const auto r1 = aie_run({"--save-map", map_file}, s.clear, run1);
  ASSERT_EQ(r1.code, 0) << r1.err;
  ASSERT_TRUE(fs::exists(map_file)) << r1.err;
  const auto m1 = metrics(run1);
  ASSERT_EQ(m1["maps"], 1) << m1.dump();

  const auto r2 = aie_run({"--load-map", map_file, "--localize"}, s.dark, run2);
  ASSERT_EQ(r2.code, 0) << r2.err;
  const auto m2 = metrics(run2);
  std::printf("run 1: %d keyframes, ATE %.4f m; run 2: loaded %d, relocalised after %s s, %d keyframes, tracked %d of %d\n",
              m1["keyframes"].get<int>(), m1["ate_rms"].get<double>(), m2["keyframes_loaded"].get<int>(),
              m2["localised_after_s"].dump().c_str(), m2["keyframes"].get<int>(), m2["frames_tracked"].get<int>(),
              m2["frames_total"].get<int>());
  EXPECT_EQ(m2["keyframes_loaded"], m1["keyframes"]);
  ASSERT_FALSE(m2["localised_after_s"].is_null()) << m2.dump();
  EXPECT_LE(m2["localised_after_s"].get<double>(), 1.0);
  // Localisation only: not one keyframe made, the atlas as loaded.
  EXPECT_EQ(m2["keyframes"], m1["keyframes"]);
  EXPECT_EQ(m2["maps"], 1);
  std::ifstream csv((run2 / "frames.csv").string());
  std::string line;
  std::getline(csv, line);
  int new_keyframes = 0;
  while (std::getline(csv, line)) {
    // index,timestamp,label,chain,enhance_ms,slam_ms,features,inliers,state,keyframe,...
    size_t at = 0;
    for (int field = 0; field < 9; ++field) at = line.find(',', at) + 1;
    new_keyframes += line.compare(at, 2, "1,") == 0;
  }
  EXPECT_EQ(new_keyframes, 0);
  EXPECT_GE(m2["frames_tracked"].get<int>(), kFrames * 9 / 10) << m2.dump();

  // Run 2 in run 1's frame: run 1's alignment to the truth, as it is.
  const auto truth = aie::eval::read_tum((s.clear / "groundtruth.txt").string());
  const auto est1 = aie::eval::read_tum((run1 / "trajectory.txt").string());
  const auto est2 = aie::eval::read_tum((run2 / "trajectory.txt").string());
  const aie::eval::EvalResult e1 = aie::eval::evaluate(est1, truth, {});
  const double ate2 = ate_in_frame(est2, e1.alignment, truth);
  std::printf("ATE: run 1 %.4f m (Sim(3)-aligned), run 2 in run 1's frame %.4f m (%.2fx)\n", e1.ate.rms, ate2,
              ate2 / e1.ate.rms);
  EXPECT_LE(ate2, 1.5 * e1.ate.rms);
}

TEST(MapReuse, AFileThatIsNotAMapOrOfAnotherCameraIsRefusedWithExitThree) {
  // A short loop of its own: the refusals need no long sequence.
  struct {
    aie::test::WorkDir dir{"aie-map-refused"};
    fs::path clear;
  } s;
  s.clear = aie::test::simulated(s.dir.path / "clear", "normal", 60, kSeed);
  const fs::path out = s.dir.path / "refused";
  const std::string not_map = (s.clear / "camera.yaml").string();
  const auto r = aie_run({"--load-map", not_map}, s.clear, out);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find(not_map + ": not an aie map file"), std::string::npos) << r.err;

  // The clear loop's map against the same loop at half size: another camera.
  const std::string map_file = (s.dir.path / "short.aiemap").string();
  const auto r1 = aie_run({"--save-map", map_file}, s.clear, s.dir.path / "short");
  ASSERT_EQ(r1.code, 0) << r1.err;
  aie::sim::SimulateOptions o;
  o.out_dir = (s.dir.path / "small").string();
  o.trajectory.frames = 20;
  o.seed = kSeed;
  o.scale = 0.5;
  aie::sim::simulate_sequence(o);
  const auto r2 = aie_run({"--load-map", map_file, "--localize"}, o.out_dir, s.dir.path / "small_run");
  EXPECT_EQ(r2.code, 3) << r2.err;
  EXPECT_NE(r2.err.find(map_file + ": not for this run: it was made with a 640x480 camera"), std::string::npos) << r2.err;
  EXPECT_FALSE(fs::exists(s.dir.path / "small_run" / "metrics.json"));
}

}  // namespace
