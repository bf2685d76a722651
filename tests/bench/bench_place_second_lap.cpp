// bench_place_second_lap: place recognition on a real second lap. The core
// maps the first lap of a simulated loop (deterministic mode); its keyframes
// are indexed in a fresh keyframe database as a loaded map is; then every
// frame of the second lap queries it (the relocalisation query, and the loop
// query over the largest map). The ground truth only judges the answer:
//   exact: the top-ranked keyframe is the true revisited keyframe, the lap-1
//          keyframe nearest the frame's true position among those viewing
//          within --view-deg of its viewing direction (issue 18's target);
//   near:  the top-ranked keyframe's true pose is within --near-cm and
//          --near-deg of the frame's.
//
//   bench_place_second_lap --sequence DIR        a folder `aie simulate --trajectory loop` wrote
//   bench_place_second_lap --simulate DIR --frames 900 --seed S --condition C
//                                                renders it first (with the simulator)
//   --enhance                                    SUB-CLAHE before the core, as the front end does in dark
//                                                or turbid water
// The lap is the ground truth's period: the first return to the start after
// the farthest point of the path. Prints one line per query kind.
#include <Eigen/Geometry>
#include <algorithm>
#include <boost/program_options.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <unordered_set>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "aie/camera/pinhole_camera.hpp"
#include "aie/dataset/sequence.hpp"
#include "aie/eval/trajectory.hpp"
#include "aie/place/vocabulary.hpp"
#include "aie/slam/data/atlas_transfer.hpp"
#include "aie/slam/feature/orb_extractor.hpp"
#include "aie/slam/log.hpp"
#include "aie/slam/system.hpp"
#ifdef AIE_HAVE_SIM
#include "aie/sim/simulate.hpp"
#endif
#include "sub_clahe.hpp"

namespace {

using aie::slam::StampedPose;

struct Sequence {
  std::vector<double> timestamps;
  std::vector<std::string> images;
  std::vector<StampedPose> truth;  // one per image, in order
};

Sequence read_sequence(const std::string& dir) {
  Sequence s;
  // The project's readers, so that a malformed line is refused naming it.
  for (const auto& f : aie::dataset::read_tum_list(dir)) {
    s.timestamps.push_back(f.timestamp);
    s.images.push_back(f.path);
  }
  for (const auto& g : aie::eval::read_tum(dir + "/groundtruth.txt").poses) {
    StampedPose p;
    p.timestamp = g.timestamp;
    p.T_world_cam = g.matrix();
    s.truth.push_back(p);
  }
  if (s.truth.size() != s.images.size())
    throw std::runtime_error(dir + ": groundtruth.txt needs one pose per image of rgb.txt");
  return s;
}

// Frames of one lap: the nearest return to the start once the path has gone
// away from it (beyond 4x as far) and come back.
size_t lap_period(const std::vector<StampedPose>& truth) {
  const Eigen::Vector3d start = truth.front().T_world_cam.translation();
  auto dist = [&](size_t i) { return (truth[i].T_world_cam.translation() - start).norm(); };
  double farthest = 0;
  size_t best = 0;
  for (size_t i = 1; i < truth.size(); ++i) {
    const double d = dist(i);
    if (best == 0) {
      farthest = std::max(farthest, d);
      if (farthest > 0.3 && d < 0.25 * farthest) best = i;
    } else if (d < dist(best)) {
      best = i;
    } else if (d > 0.25 * farthest) {
      break;
    }
  }
  return best;
}

// Where the optical axis meets the floor's base plane (z = 0): the place the camera sees.
Eigen::Vector3d seen_place(const Eigen::Isometry3d& T_wc) {
  const Eigen::Vector3d c = T_wc.translation(), axis = T_wc.linear().col(2);
  return axis.z() < -1e-6 ? Eigen::Vector3d(c - (c.z() / axis.z()) * axis) : c;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

struct Score {
  int queries = 0, answered = 0, exact = 0, among3 = 0, exact_seen = 0, near = 0, within_10cm = 0, near_among = 0;
  size_t candidates = 0;  // returned, over all queries
  std::vector<double> top_error_cm;  // the top keyframe's distance from the frame's true position
  void print(const char* kind) const {
    std::vector<double> e = top_error_cm;
    std::sort(e.begin(), e.end());
    auto pct = [&](double q) { return e.empty() ? 0.0 : e[static_cast<size_t>(q * (e.size() - 1))]; };
    const double n = std::max(1, queries);
    std::printf("%-15s queries %4d  answered %5.1f%%  exact %5.1f%%  among 3 nearest %5.1f%%  exact by seen place %5.1f%%  near %5.1f%%  within 10 cm %5.1f%%  a near one among the candidates %5.1f%% (%.1f per query)  "
                "top-keyframe error cm: median %.1f p90 %.1f max %.1f\n",
                kind, queries, 100 * answered / n, 100 * exact / n, 100 * among3 / n, 100 * exact_seen / n, 100 * near / n, 100 * within_10cm / n, 100 * near_among / n, candidates / n, pct(0.5),
                pct(0.9), pct(1.0));
  }
};

// The image as the core gets it: gray, after SUB-CLAHE (the front end's
// enhancer for dark and turbid water) where `enhance` says so.
cv::Mat load_gray(const std::string& path, bool enhance) {
  if (!enhance) return cv::imread(path, cv::IMREAD_GRAYSCALE);
  cv::Mat enhanced, gray;
  aie::clahe_sub::sub_clahe(cv::imread(path, cv::IMREAD_COLOR), enhanced, {});
  cv::cvtColor(enhanced, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

}  // namespace

int main(int argc, char** argv) {
  namespace po = boost::program_options;
  std::string sequence_dir, simulate_dir, condition = "normal";
  int frames = 900;
  double speed = 0.2;
  bool enhance = false;
  uint64_t seed = 1;
  double view_deg = 30, near_cm = 20, near_deg = 20;
  po::options_description desc("bench_place_second_lap");
  desc.add_options()("help,h", "this help")("sequence", po::value(&sequence_dir), "folder of `aie simulate --trajectory loop`")(
      "simulate", po::value(&simulate_dir), "render a loop into DIR first (when it has no rgb.txt)")(
      "frames", po::value(&frames)->default_value(900), "frames to render (20 fps; a lap is ~390)")(
      "enhance", po::bool_switch(&enhance), "SUB-CLAHE every image first (lap 1 and the queries)")(
      "speed", po::value(&speed)->default_value(0.2), "mean speed to render at, m/s")(
      "seed", po::value(&seed)->default_value(1), "simulator seed")(
      "condition", po::value(&condition)->default_value("normal"), "simulator condition")(
      "view-deg", po::value(&view_deg)->default_value(30), "the true keyframe views within this of the frame")(
      "near-cm", po::value(&near_cm)->default_value(20), "near: the top keyframe within this distance")(
      "near-deg", po::value(&near_deg)->default_value(20), "near: and within this viewing angle");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, desc), vm);
    po::notify(vm);
  } catch (const std::exception& e) {
    std::cerr << "bench_place_second_lap: " << e.what() << "\n";
    return 2;
  }
  if (vm.count("help") || (sequence_dir.empty() && simulate_dir.empty())) {
    std::cout << desc << "\n";
    return vm.count("help") ? 0 : 2;
  }
  try {
    if (!simulate_dir.empty()) {
#ifdef AIE_HAVE_SIM
      if (!std::filesystem::exists(simulate_dir + "/rgb.txt")) {
        aie::sim::SimulateOptions sim;
        sim.out_dir = simulate_dir;
        sim.condition = condition;
        sim.seed = seed;
        sim.trajectory.shape = "loop";
        sim.trajectory.frames = frames;
        sim.trajectory.speed = speed;
        aie::sim::simulate_sequence(sim);
      }
      sequence_dir = simulate_dir;
#else
      std::cerr << "bench_place_second_lap: built without the simulator\n";
      return 2;
#endif
    }
    const Sequence seq = read_sequence(sequence_dir);
    const size_t lap = lap_period(seq.truth);
    if (2 * lap > seq.images.size() || lap < 20)
      throw std::runtime_error("the sequence holds no second lap (lap of " + std::to_string(lap) + " frames, " +
                               std::to_string(seq.images.size()) + " frames)");
    const aie::camera::PinholeCamera camera = aie::camera::load_camera_yaml(sequence_dir + "/camera.yaml");
    aie::slam::log::set_level(aie::slam::log::Level::error);

    // Lap 1 through the core, as `aie run --deterministic` tracks it.
    aie::slam::Config config;
    config.deterministic = true;
    aie::slam::AtlasSnapshot atlas_snapshot;
    {
      aie::slam::System slam(camera, config);
      aie::slam::FrameInfo info;
      info.enhanced = enhance;
      for (size_t i = 0; i < lap; ++i) slam.track(load_gray(seq.images[i], enhance), seq.timestamps[i], info);
      slam.shutdown();
      atlas_snapshot = slam.export_atlas();
    }
    const auto vocabulary = aie::place::Vocabulary::load(AIE_SHIPPED_VOCABULARY);
    const auto geometry = std::make_shared<const aie::slam::CameraGeometry>(camera);
    const auto pyramid = std::make_shared<const aie::slam::ScalePyramid>(config.levels, config.scale_factor);
    aie::slam::Atlas atlas;
    aie::slam::KeyFrameDatabase database(vocabulary.word_count());
    aie::slam::restore_atlas(atlas_snapshot, atlas, geometry, pyramid, &vocabulary, &database);

    // Each keyframe's true pose (by its frame's timestamp); the largest map for the loop query.
    std::map<uint64_t, Eigen::Isometry3d> keyframe_truth;
    uint64_t largest_map = 0;
    size_t largest = 0;
    for (const auto& m : atlas_snapshot.maps) {
      if (m.keyframes.size() > largest) largest = m.keyframes.size(), largest_map = m.id;
      for (const auto& kf : m.keyframes) {
        const auto it = std::lower_bound(seq.timestamps.begin(), seq.timestamps.end(), kf.timestamp - 1e-6);
        keyframe_truth[kf.id] = seq.truth[static_cast<size_t>(it - seq.timestamps.begin())].T_world_cam;
      }
    }
    // Every indexed keyframe with its words, for the best-score ceiling.
    std::map<uint64_t, std::shared_ptr<const aie::slam::ViewWords>> keyframe_words;
    std::map<uint64_t, std::shared_ptr<aie::slam::KeyFrame>> keyframes;
    for (const auto& m : atlas.maps()) {
      aie::slam::MapLock lock(m->mutex);
      for (const auto& [id, kf] : m->keyframes())
        if (database.contains(id)) keyframes[id] = kf, keyframe_words[id] = kf->words;
    }
    std::printf("sequence %s: %zu frames, lap %zu frames; lap 1: %zu maps, %zu keyframes indexed\n",
                sequence_dir.c_str(), seq.images.size(), lap, atlas_snapshot.maps.size(), database.size());

    aie::slam::OrbParams orb;
    orb.features = config.features;
    orb.levels = config.levels;
    orb.scale_factor = config.scale_factor;
    orb.ini_fast = config.ini_fast;
    orb.min_fast = config.min_fast;
    const aie::slam::OrbExtractor extractor(orb);
    Score reloc, loop, best_score;
    int unmapped = 0;
    const std::unordered_set<uint64_t> no_exclusions;  // a lap-2 frame is in no map
    for (size_t i = lap; i < 2 * lap; ++i) {
      const Eigen::Isometry3d& T = seq.truth[i].T_world_cam;
      const Eigen::Vector3d view = T.linear().col(2);
      // The true revisited keyframe: the nearest of those viewing this way (then the next two).
      std::vector<std::pair<double, uint64_t>> by_distance;
      for (const auto& [id, Tk] : keyframe_truth)
        if (database.contains(id) && angle_deg(Tk.linear().col(2), view) <= view_deg)
          by_distance.emplace_back((Tk.translation() - T.translation()).norm(), id);
      std::sort(by_distance.begin(), by_distance.end());
      // A place lap 1 did not map (tracking lost there) is no revisit.
      if (by_distance.empty() || 100 * by_distance.front().first > near_cm) {
        ++unmapped;
        continue;
      }
      const uint64_t truth_id = by_distance.front().second;
      // The alternative truth: the keyframe that sees the place nearest to the one this frame sees.
      uint64_t seen_id = truth_id;
      double seen_dist = 1e300;
      for (const auto& [d, id] : by_distance) {
        const double e = (seen_place(keyframe_truth.at(id)) - seen_place(T)).norm();
        if (e < seen_dist) seen_dist = e, seen_id = id;
      }
      auto among_nearest = [&](uint64_t id) {
        for (size_t k = 0; k < std::min<size_t>(3, by_distance.size()); ++k)
          if (by_distance[k].second == id) return true;
        return false;
      };
      std::vector<cv::KeyPoint> keypoints;
      cv::Mat descriptors;
      extractor.extract(load_gray(seq.images[i], enhance), keypoints, descriptors);
      const auto words = aie::slam::compute_words(vocabulary, descriptors);
      auto judge = [&](Score& s, const std::vector<aie::slam::KeyFrameDatabase::Candidate>& c) {
        ++s.queries;
        s.candidates += c.size();
        if (c.empty()) return;
        ++s.answered;
        const Eigen::Isometry3d& Tk = keyframe_truth.at(c.front().keyframe->id);
        const double cm = 100 * (Tk.translation() - T.translation()).norm();
        s.top_error_cm.push_back(cm);
        if (c.front().keyframe->id == truth_id) ++s.exact;
        if (among_nearest(c.front().keyframe->id)) ++s.among3;
        if (c.front().keyframe->id == seen_id) ++s.exact_seen;
        if (cm <= near_cm && angle_deg(Tk.linear().col(2), view) <= near_deg) ++s.near;
        if (cm <= 10 && angle_deg(Tk.linear().col(2), view) <= near_deg) ++s.within_10cm;
        // The relocaliser tries every candidate in turn, not only the first.
        for (const auto& candidate : c) {
          const Eigen::Isometry3d& Tc = keyframe_truth.at(candidate.keyframe->id);
          if (100 * (Tc.translation() - T.translation()).norm() <= near_cm &&
              angle_deg(Tc.linear().col(2), view) <= near_deg) {
            ++s.near_among;
            break;
          }
        }
      };
      judge(reloc, database.relocalisation_candidates(words->bow));
      judge(loop, database.loop_candidates(largest_map, UINT64_MAX, words->bow, no_exclusions, 0.0));
      // The ceiling of the words alone: the best-scored keyframe of all (no 80% rule, no grouping).
      aie::slam::KeyFrameDatabase::Candidate best;
      for (const auto& [id, kw] : keyframe_words) {
        const double score = aie::place::score(words->bow, kw->bow);
        if (!best.keyframe || score > best.score) best.score = score, best.keyframe = keyframes.at(id);
      }
      judge(best_score, {best});
    }
    std::printf("lap 2: %zu frames, %d of them at places lap 1 left unmapped (no keyframe within %.0f cm, %.0f deg)\n",
                lap, unmapped, near_cm, view_deg);
    reloc.print("relocalisation");
    loop.print("loop (1 map)");
    best_score.print("best BoW score");
  } catch (const std::exception& e) {
    std::cerr << "bench_place_second_lap: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
