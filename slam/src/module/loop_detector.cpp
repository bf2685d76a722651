#include "aie/slam/module/loop_detector.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_set>

#include "aie/slam/data/keyframe_database.hpp"
#include "aie/slam/data/map.hpp"
#include "aie/slam/feature/orb_matcher.hpp"
#include "aie/slam/feature/sim3_search.hpp"
#include "aie/slam/log.hpp"
#include "aie/slam/optimize/sim3_refinement.hpp"

namespace aie::slam {

namespace {

// ORB-SLAM's guided-search windows (px at level 0): through the first Sim(3),
// and around the loop keyframe with the refined one.
constexpr double kSim3SearchRadiusPx = 7.5;
constexpr double kLoopSearchRadiusPx = 10.0;
// The candidate's best neighbours matched with it by bag of words (ORB-SLAM3's 5).
constexpr int kWindowNeighbours = 5;
// A RANSAC hypothesis is polished from twice its sample's size on: below it
// is no hypothesis at all.
constexpr int kMinInliersToPolish = 6;

// The correspondences of matches12 (current keypoint -> loop point) as the
// two cameras see them; `keypoint` gives each one's current keypoint.
std::vector<Sim3Match> sim3_matches(const KeyFrame& current, const KeyFrame& candidate,
                                    const std::vector<std::shared_ptr<MapPoint>>& matches12, std::vector<int>& keypoint)
    AIE_REQUIRES(map_data) {
  std::vector<Sim3Match> out;
  keypoint.clear();
  const ScalePyramid& pyr = *current.pyramid;
  for (size_t i = 0; i < matches12.size(); ++i) {
    const auto& mp2 = matches12[i];
    const auto& mp1 = current.map_points[i];
    if (!mp2 || mp2->bad || !mp1 || mp1->bad) continue;
    Sim3Match m;
    m.p1 = current.T_cw * mp1->position;
    m.p2 = candidate.T_cw * mp2->position;
    m.x1 = current.features->undistorted[i];
    m.sigma2_1 = pyr.sigma2[current.features->keypoints[i].octave];
    auto obs = mp2->observations.find(candidate.id);
    if (obs != mp2->observations.end()) {
      const int i2 = obs->second.second;
      m.x2 = candidate.features->undistorted[i2];
      m.sigma2_2 = candidate.pyramid->sigma2[candidate.features->keypoints[i2].octave];
    } else {
      // A point of the candidate's neighbours that it does not observe: it
      // stands where the map puts it, so only image 1 tests it.
      if (m.p2.z() <= 0 || !candidate.camera->in_image(candidate.camera->project(m.p2))) continue;
      m.x2 = candidate.camera->project(m.p2);
      m.sigma2_2 = m.sigma2_1;
    }
    out.push_back(m);
    keypoint.push_back(static_cast<int>(i));
  }
  return out;
}

}  // namespace

void LoopDetector::loop_closed(uint64_t keyframe_id) {
  has_loop_ = true;
  last_loop_keyframe_id_ = keyframe_id;
  groups_.clear();
}

std::optional<LoopMatch> LoopDetector::detect(const std::shared_ptr<Map>& map,
                                              const std::shared_ptr<KeyFrame>& keyframe) {
  last_ = LoopDetection();
  std::shared_ptr<const ViewWords> words;
  std::unordered_set<uint64_t> excluded;
  double min_score = 1;
  {
    MapLock lock(map->mutex);
    if (keyframe->bad || !keyframe->words || !keyframe->features) return std::nullopt;
    if (groups_map_id_ != map->id) {
      groups_.clear();
      groups_map_id_ = map->id;
    }
    if (map->keyframes().size() < static_cast<size_t>(params_.min_keyframes)) return std::nullopt;
    if (has_loop_ && keyframe->id < last_loop_keyframe_id_ + params_.keyframes_after_loop) return std::nullopt;
    words = keyframe->words;
    excluded.insert(keyframe->id);
    // The least score of a covisible neighbour: a loop must look at least as alike.
    for (KeyFrame* nb : keyframe->best_covisibles(-1)) {
      excluded.insert(nb->id);
      if (nb->words) min_score = std::min(min_score, aie::place::score(words->bow, nb->words->bow));
    }
  }
  const std::vector<KeyFrameDatabase::Candidate> candidates =
      params_.other_maps ? database_.merge_candidates(map->id, words->bow, min_score)
                         : database_.loop_candidates(map->id, keyframe->id, words->bow, excluded, min_score);
  last_.candidates = static_cast<int>(candidates.size());
  std::vector<CandidateGroup> candidate_groups;
  if (!params_.other_maps) {
    MapLock lock(map->mutex);
    if (candidates.empty()) {
      groups_.clear();
      return std::nullopt;
    }
    for (const KeyFrameDatabase::Candidate& c : candidates) add_group(c, candidate_groups);
    const std::vector<const KeyFrameDatabase::Candidate*> consistent = consistent_candidates(candidate_groups);
    if (keyframe->bad) return std::nullopt;
    ScopedStep step(times_, "loop_sim3");
    for (const KeyFrameDatabase::Candidate* candidate : consistent) {
      std::optional<LoopMatch> match = match_candidate(*map, *map, *keyframe, *candidate->keyframe);
      if (match) {
        match->loop_map = candidate->map;
        return match;
      }
    }
    return std::nullopt;
  }
  // Merge mode: each candidate's group under its own map's mutex, then the
  // Sim(3) with both maps held.
  if (candidates.empty()) {
    groups_.clear();
    return std::nullopt;
  }
  for (const KeyFrameDatabase::Candidate& c : candidates) {
    MapLock lock(c.map->mutex);
    add_group(c, candidate_groups);
  }
  const std::vector<const KeyFrameDatabase::Candidate*> consistent = consistent_candidates(candidate_groups);
  ScopedStep step(times_, "loop_sim3");
  for (const KeyFrameDatabase::Candidate* candidate : consistent) {
    MapPairLock both(map->mutex, map->id, candidate->map->mutex, candidate->map->id);
    if (keyframe->bad) return std::nullopt;
    std::optional<LoopMatch> match = match_candidate(*map, *candidate->map, *keyframe, *candidate->keyframe);
    if (match) {
      match->loop_map = candidate->map;
      return match;
    }
  }
  return std::nullopt;
}

void LoopDetector::add_group(const KeyFrameDatabase::Candidate& c, std::vector<CandidateGroup>& out) const {
  if (c.keyframe->bad || (params_.other_maps && c.map->collapsed)) return;
  CandidateGroup cg;
  cg.candidate = &c;
  cg.group.keyframes.insert(c.keyframe->id);
  for (KeyFrame* nb : c.keyframe->best_covisibles(-1)) cg.group.keyframes.insert(nb->id);
  out.push_back(std::move(cg));
}

std::vector<const KeyFrameDatabase::Candidate*> LoopDetector::consistent_candidates(
    const std::vector<CandidateGroup>& candidate_groups) {
  // Consistency: a candidate's group (it and its neighbours) must share a
  // keyframe with a group of the previous keyframe's candidates, for
  // params_.consistency keyframes in a row.
  std::vector<Group> groups;
  std::vector<bool> continued(groups_.size(), false);
  std::vector<const KeyFrameDatabase::Candidate*> consistent;
  for (const CandidateGroup& cg : candidate_groups) {
    const Group& group = cg.group;
    bool enough = false, continues_any = false;
    for (size_t g = 0; g < groups_.size(); ++g) {
      const bool shares = std::any_of(group.keyframes.begin(), group.keyframes.end(),
                                      [&](uint64_t id) { return groups_[g].keyframes.count(id) > 0; });
      if (!shares) continue;
      continues_any = true;
      const int consistency = groups_[g].consistency + 1;
      if (!continued[g]) {
        groups.push_back({group.keyframes, consistency});
        continued[g] = true;
      }
      if (consistency >= params_.consistency && !enough) {
        consistent.push_back(cg.candidate);
        enough = true;
      }
    }
    if (!continues_any) groups.push_back({group.keyframes, 0});
  }
  groups_ = std::move(groups);
  last_.consistent = static_cast<int>(consistent.size());
  return consistent;
}

std::optional<LoopDetector::Verified> LoopDetector::verify(KeyFrame& current, KeyFrame& candidate, bool record,
                                                          uint64_t seed) {
  if (candidate.bad || !candidate.words || !candidate.features) return std::nullopt;
  // Bag-of-words matches of the current keyframe's points with those of the
  // candidate and its best neighbours (ORB-SLAM3's covisibility window): in
  // dark or turbid water one keyframe alone shares too few.
  Verified v;
  v.matches12.assign(current.size(), nullptr);
  std::vector<KeyFrame*> window = candidate.best_covisibles(kWindowNeighbours);
  window.insert(window.begin(), &candidate);
  for (const KeyFrame* kf : window) {
    if (kf->bad || !kf->words || !kf->features) continue;
    std::vector<std::shared_ptr<MapPoint>> found;
    search_by_bow(current, current.words->direct, *kf, kf->words->direct, found);
    for (size_t i = 0; i < found.size() && i < v.matches12.size(); ++i)
      if (found[i] && !v.matches12[i]) v.matches12[i] = found[i];
  }
  const int bow_matches = static_cast<int>(
      std::count_if(v.matches12.begin(), v.matches12.end(), [](const auto& mp) { return mp != nullptr; }));
  std::vector<Sim3Match> matches = sim3_matches(current, candidate, v.matches12, v.keypoint);
  if (record && log::enabled(log::Level::debug))
    log::writef(log::Level::debug, "loop candidate kf %llu for kf %llu: %d BoW matches, %zu between points",
                static_cast<unsigned long long>(candidate.id), static_cast<unsigned long long>(current.id),
                bow_matches, matches.size());
  if (static_cast<int>(matches.size()) < params_.min_bow_matches) return std::nullopt;
  Sim3RansacParams ransac;
  ransac.min_inliers = params_.min_ransac_inliers;
  ransac.seed = seed;
  Sim3Estimate estimate = estimate_sim3_ransac(matches, *current.camera, *candidate.camera, ransac);
  // Polished before it is judged: how many of a true loop's matches three
  // noisy points explain depends on the seed, which must not decide a loop.
  if (estimate.inliers >= kMinInliersToPolish)
    polish_sim3(matches, estimate, *current.camera, *candidate.camera, ransac.chi2);
  if (record) last_.best_sim3_inliers = std::max(last_.best_sim3_inliers, estimate.inliers);
  if (estimate.inliers < params_.min_ransac_inliers) return std::nullopt;
  // Only the inliers go on; the similarity finds the matches the words missed.
  v.guided.assign(current.size(), nullptr);
  for (size_t k = 0; k < matches.size(); ++k)
    if (estimate.inlier[k]) v.guided[v.keypoint[k]] = v.matches12[v.keypoint[k]];
  v.S12 = estimate.S12;
  search_by_sim3(current, candidate, v.guided, v.S12, kSim3SearchRadiusPx);
  v.matches = sim3_matches(current, candidate, v.guided, v.keypoint);
  v.inlier.assign(v.matches.size(), true);
  v.inliers = refine_sim3(v.matches, v.inlier, v.S12, *current.camera, *candidate.camera);
  if (record) last_.best_sim3_inliers = std::max(last_.best_sim3_inliers, v.inliers);
  if (v.inliers < params_.min_sim3_inliers) return std::nullopt;
  return v;
}

std::optional<LoopMatch> LoopDetector::match_candidate(const Map& map, const Map& candidate_map, KeyFrame& current,
                                                       KeyFrame& candidate) {
  std::optional<Verified> verified = verify(current, candidate, true, params_.seed + 104729 * attempts_++);
  if (!verified) return std::nullopt;
  const Sim3& S12 = verified->S12;
  const int inliers = verified->inliers;
  const std::vector<Sim3Match>& matches = verified->matches;
  const std::vector<bool>& inlier = verified->inlier;
  const std::vector<int>& keypoint = verified->keypoint;
  const std::vector<std::shared_ptr<MapPoint>>& guided = verified->guided;

  LoopMatch loop;
  loop.loop_keyframe = candidate.shared_from_this();
  loop.sim3_inliers = inliers;
  loop.S_cw = S12 * Sim3(candidate.T_cw);
  loop.matches.assign(current.size(), nullptr);
  for (size_t k = 0; k < matches.size(); ++k)
    if (inlier[k]) loop.matches[keypoint[k]] = guided[keypoint[k]];
  // The points around the loop keyframe, projected with the corrected pose.
  std::unordered_set<const MapPoint*> seen;
  std::vector<KeyFrame*> around = candidate.best_covisibles(-1);
  around.push_back(&candidate);
  for (const KeyFrame* kf : around)
    for (const auto& mp : kf->map_points)
      if (mp && !mp->bad && seen.insert(mp.get()).second) loop.loop_points.push_back(mp);
  search_by_projection_sim3(current, loop.S_cw, loop.loop_points, loop.matches, kLoopSearchRadiusPx);
  loop.matches_total = static_cast<int>(
      std::count_if(loop.matches.begin(), loop.matches.end(), [](const auto& mp) { return mp != nullptr; }));
  if (log::enabled(log::Level::debug))
    log::writef(log::Level::debug, "loop candidate kf %llu for kf %llu: %d Sim(3) inliers, %d matches, scale %.3f",
                static_cast<unsigned long long>(candidate.id), static_cast<unsigned long long>(current.id), inliers,
                loop.matches_total, loop.S_cw.s);
  if (loop.matches_total < params_.min_matches) return std::nullopt;
  if (params_.other_maps ? !continuous(map, candidate_map, current, loop.S_cw)
                         : !plausible(map, current, candidate, loop.S_cw)) {
    last_.refused_as_implausible = true;
    last_.refusal = params_.other_maps ? "the motion check" : "the drift bound";
    return std::nullopt;
  }
  // Merges only: the drift bound already refuses the look-alike loops.
  if (params_.other_maps && ambiguous(map, candidate_map, current, candidate, loop)) {
    last_.refused_as_implausible = true;
    last_.refusal = "a rival place";
    return std::nullopt;
  }
  return loop;
}

LoopDetector::Rival LoopDetector::rival(const Map& map, KeyFrame& current, const std::unordered_set<uint64_t>& skip,
                                        const Sim3& S_cw, double separation) {
  std::vector<std::pair<double, KeyFrame*>> scored;
  for (const auto& [id, kf] : map.keyframes())
    if (!kf->bad && kf->words && kf->features && !skip.count(id))
      scored.emplace_back(aie::place::score(current.words->bow, kf->words->bow), kf.get());
  std::stable_sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  if (scored.size() > static_cast<size_t>(params_.rival_keyframes)) scored.resize(params_.rival_keyframes);
  const Sim3 S_wc = S_cw.inverse();
  Rival r;
  r.checked = static_cast<int>(scored.size());
  for (const auto& [score, kf] : scored) {
    const std::optional<Verified> v = verify(current, *kf, false, params_.seed + 7919 + 104729 * rival_attempts_++);
    if (!v || v->inliers <= r.inliers) continue;
    const Sim3 S_wc_kf = (v->S12 * Sim3(kf->T_cw)).inverse();
    const double shift = (S_wc_kf.t - S_wc.t).norm();
    const double rotation = Eigen::AngleAxisd(S_wc_kf.R.transpose() * S_wc.R).angle();
    if (shift <= separation && rotation <= params_.rival_rotation_deg * M_PI / 180.0) continue;  // the same place
    r.inliers = v->inliers;
    r.keyframe_id = kf->id;
    r.shift_depths = separation > 0 ? shift * params_.rival_shift_depths / separation : 0;
  }
  return r;
}

bool LoopDetector::ambiguous(const Map& map, const Map& candidate_map, KeyFrame& current, const KeyFrame& candidate,
                             const LoopMatch& match) {
  if (params_.rival_keyframes <= 0) return false;
  // The candidate's window gave the match itself, and the current keyframe's
  // best neighbours see its own place: the rest are judged by the pose they
  // give, as a neighbour of a wide view may also see a period further.
  std::unordered_set<uint64_t> window{candidate.id, current.id};
  for (const KeyFrame* kf : candidate.best_covisibles(kWindowNeighbours)) window.insert(kf->id);
  std::unordered_set<uint64_t> around{current.id};
  for (const KeyFrame* kf : current.best_covisibles(kWindowNeighbours)) around.insert(kf->id);
  // A loop's: the current keyframe's every neighbour gives its pose before
  // the correction, which the drift sets apart from the loop's.
  if (!params_.other_maps)
    for (const KeyFrame* kf : current.best_covisibles(-1)) window.insert(kf->id);
  // Elsewhere in the candidate's map: a pose other than the match's.
  const Rival there =
      rival(candidate_map, current, window, match.S_cw, params_.rival_shift_depths * candidate.median_depth());
  // In the current keyframe's own map (merge mode): a pose other than its own,
  // i.e. its place repeats where it has been.
  const Rival here = params_.other_maps ? rival(map, current, around, Sim3(current.T_cw),
                                                params_.rival_shift_depths * current.median_depth())
                                        : Rival();
  const Rival& worst = here.inliers > there.inliers ? here : there;
  last_.rival_inliers = worst.inliers;
  const bool refused = worst.inliers >= params_.max_rival_ratio * match.sim3_inliers;
  if (log::enabled(refused ? log::Level::info : log::Level::debug))
    log::writef(refused ? log::Level::info : log::Level::debug,
                "%s kf %llu with %llu (%d Sim(3) inliers): rival place in the %s map at kf %llu, %d inliers, %.2f "
                "median depths away (%d + %d keyframes checked, the other map's rival %d)%s",
                params_.other_maps ? "merge" : "loop", static_cast<unsigned long long>(current.id),
                static_cast<unsigned long long>(candidate.id), match.sim3_inliers,
                &worst == &here ? "own" : "candidate's", static_cast<unsigned long long>(worst.keyframe_id),
                worst.inliers, worst.shift_depths, there.checked, here.checked,
                (&worst == &here ? there : here).inliers, refused ? ": refused as ambiguous" : "");
  return refused;
}

bool LoopDetector::continuous(const Map& active, const Map& other, const KeyFrame& current, const Sim3& S_cw) const {
  const Sim3 S_ao = Sim3(current.T_cw).inverse() * S_cw;
  struct Stop {
    double t;
    Eigen::Vector3d center;  // in the merged (active map's) frame
    int side;                // 0: active, 1: other
  };
  std::vector<Stop> stops;
  for (const auto& [id, kf] : active.keyframes())
    if (!kf->bad) stops.push_back({kf->timestamp, kf->camera_center(), 0});
  for (const auto& [id, kf] : other.keyframes())
    if (!kf->bad) stops.push_back({kf->timestamp, S_ao * kf->camera_center(), 1});
  std::stable_sort(stops.begin(), stops.end(), [](const Stop& a, const Stop& b) { return a.t < b.t; });
  // Each map's median speed between its consecutive keyframes.
  double median_speed[2] = {0, 0};
  for (int side = 0; side < 2; ++side) {
    std::vector<double> speeds;
    const Stop* previous = nullptr;
    for (const Stop& s : stops) {
      if (s.side != side) continue;
      if (previous && s.t > previous->t) speeds.push_back((s.center - previous->center).norm() / (s.t - previous->t));
      previous = &s;
    }
    if (speeds.empty()) continue;
    std::nth_element(speeds.begin(), speeds.begin() + speeds.size() / 2, speeds.end());
    median_speed[side] = speeds[speeds.size() / 2];
  }
  const double faster = std::max(median_speed[0], median_speed[1]);
  const double slower = std::min(median_speed[0], median_speed[1]);
  const bool speeds_agree = slower > 0 ? faster / slower <= params_.max_speed_ratio : true;
  // Every hand-over in time between the maps.
  const double margin = params_.min_shift_depths * current.median_depth();
  double worst = 0;  // the largest step over what it may be
  for (size_t k = 1; k < stops.size(); ++k) {
    if (stops[k].side == stops[k - 1].side) continue;
    const double step = (stops[k].center - stops[k - 1].center).norm();
    const double allowed = params_.max_gap_speed_factor * faster * (stops[k].t - stops[k - 1].t) + margin;
    worst = std::max(worst, step / allowed);
  }
  if (log::enabled(log::Level::debug))
    log::writef(log::Level::debug,
                "merge kf %llu: median speeds %.3f (active) and %.3f (other), worst hand-over %.2f of its bound",
                static_cast<unsigned long long>(current.id), median_speed[0], median_speed[1], worst);
  return speeds_agree && worst <= 1.0;
}

bool LoopDetector::plausible(const Map& map, const KeyFrame& current, const KeyFrame& loop, const Sim3& S_cw) const {
  if (!(S_cw.s < params_.max_scale && S_cw.s > 1.0 / params_.max_scale)) return false;
  const double rotation = Eigen::AngleAxisd(S_cw.R * current.T_cw.rotation().transpose()).angle();
  if (rotation > params_.max_rotation_deg * M_PI / 180.0) return false;
  const Eigen::Vector3d corrected_center = S_cw.inverse().t;
  const double shift = (corrected_center - current.camera_center()).norm();
  // The path the camera took between the two, along the keyframes still alive.
  double path = 0;
  const KeyFrame* previous = nullptr;
  for (auto it = map.keyframes().lower_bound(loop.id); it != map.keyframes().end() && it->first <= current.id; ++it) {
    if (it->second->bad) continue;
    if (previous) path += (it->second->camera_center() - previous->camera_center()).norm();
    previous = it->second.get();
  }
  const double allowed = std::max(params_.max_shift_of_path * path, params_.min_shift_depths * current.median_depth());
  if (log::enabled(log::Level::debug))
    log::writef(log::Level::debug, "loop kf %llu -> %llu: shift %.3f of %.3f allowed (path %.3f), rotation %.1f deg",
                static_cast<unsigned long long>(current.id), static_cast<unsigned long long>(loop.id), shift, allowed,
                path, rotation * 180 / M_PI);
  return shift <= allowed;
}

}  // namespace aie::slam
