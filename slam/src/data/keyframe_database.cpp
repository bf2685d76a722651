#include "aie/slam/data/keyframe_database.hpp"

#include <algorithm>
#include <cmath>

#include "aie/slam/data/map.hpp"

namespace aie::slam {

std::shared_ptr<const ViewWords> compute_words(const aie::place::Vocabulary& vocabulary, const cv::Mat& descriptors) {
  auto words = std::make_shared<ViewWords>();
  if (!vocabulary.empty() && !descriptors.empty())
    vocabulary.transform(descriptors, words->bow, words->direct, kWordsLevelsUp);
  return words;
}

void KeyFrameDatabase::add(const std::shared_ptr<Map>& map, const std::shared_ptr<KeyFrame>& keyframe,
                           std::shared_ptr<const ViewWords> words) {
  MutexLock lock(mutex_);
  erase_locked(keyframe->id);
  for (const auto& [word, weight] : words->bow)
    if (word < inverted_.size()) inverted_[word].push_back(keyframe->id);
  entries_[keyframe->id] = {map, keyframe, std::move(words)};
}

void KeyFrameDatabase::erase(uint64_t keyframe_id) {
  MutexLock lock(mutex_);
  erase_locked(keyframe_id);
}

void KeyFrameDatabase::erase_locked(uint64_t keyframe_id) {
  auto it = entries_.find(keyframe_id);
  if (it == entries_.end()) return;
  for (const auto& [word, weight] : it->second.words->bow) {
    if (word >= inverted_.size()) continue;
    auto& ids = inverted_[word];
    ids.erase(std::remove(ids.begin(), ids.end(), keyframe_id), ids.end());
  }
  entries_.erase(it);
}

size_t KeyFrameDatabase::size() const {
  MutexLock lock(mutex_);
  return entries_.size();
}

bool KeyFrameDatabase::contains(uint64_t keyframe_id) const {
  MutexLock lock(mutex_);
  return entries_.count(keyframe_id) > 0;
}

std::vector<KeyFrameDatabase::Candidate> KeyFrameDatabase::score_shared_words(
    const aie::place::BowVector& bow, const std::function<bool(const Entry&)>& eligible, double min_score) const {
  std::vector<Candidate> scored;
  MutexLock lock(mutex_);
  std::unordered_map<uint64_t, int> shared;
  for (const auto& [word, weight] : bow) {
    if (word >= inverted_.size()) continue;
    for (uint64_t id : inverted_[word])
      if (eligible(entries_.at(id))) ++shared[id];
  }
  // Shared words relative to both vectors' sizes (binary cosine): the
  // initialiser's keyframes have five times the features, and by a raw
  // count they would share the most words with any view.
  std::vector<std::pair<uint64_t, double>> overlap;
  overlap.reserve(shared.size());
  double max_overlap = 0;
  for (const auto& [id, n] : shared) {
    const double o = n / std::sqrt(static_cast<double>(bow.size()) * entries_.at(id).words->bow.size());
    overlap.emplace_back(id, o);
    max_overlap = std::max(max_overlap, o);
  }
  for (const auto& [id, o] : overlap) {
    if (o < 0.8 * max_overlap) continue;
    const Entry& e = entries_.at(id);
    const double score = aie::place::score(bow, e.words->bow);
    if (score < min_score) continue;
    scored.push_back({e.map, e.keyframe, e.words, score, 0});
  }
  return scored;
}

std::vector<KeyFrameDatabase::Candidate> KeyFrameDatabase::relocalisation_candidates(
    const aie::place::BowVector& bow) const {
  return best_of_covisible_groups(score_shared_words(bow, [](const Entry&) { return true; }, 0.0));
}

std::vector<KeyFrameDatabase::Candidate> KeyFrameDatabase::loop_candidates(
    uint64_t map_id, uint64_t before_id, const aie::place::BowVector& bow,
    const std::unordered_set<uint64_t>& excluded, double min_score) const {
  return best_of_covisible_groups(score_shared_words(
      bow,
      [&](const Entry& e) {
        return e.map->id == map_id && e.keyframe->id < before_id && !excluded.count(e.keyframe->id);
      },
      min_score));
}

std::vector<KeyFrameDatabase::Candidate> KeyFrameDatabase::merge_candidates(uint64_t map_id,
                                                                           const aie::place::BowVector& bow,
                                                                           double min_score) const {
  return best_of_covisible_groups(
      score_shared_words(bow, [&](const Entry& e) { return e.map->id != map_id; }, min_score));
}

void KeyFrameDatabase::reassign(uint64_t from_map_id, const std::shared_ptr<Map>& into) {
  MutexLock lock(mutex_);
  for (auto& [id, e] : entries_)
    if (e.map->id == from_map_id) e.map = into;
}

std::vector<KeyFrameDatabase::Candidate> KeyFrameDatabase::best_of_covisible_groups(
    std::vector<Candidate> scored) const {
  if (scored.empty()) return {};
  std::sort(scored.begin(), scored.end(), [](const Candidate& a, const Candidate& b) {
    return a.keyframe->id < b.keyframe->id;
  });
  std::unordered_map<uint64_t, size_t> index;
  for (size_t i = 0; i < scored.size(); ++i) index[scored[i].keyframe->id] = i;

  // The covisibility step, one map lock at a time.
  std::vector<int> best_of_group(scored.size(), -1);
  std::vector<bool> alive(scored.size(), false);
  std::vector<size_t> order(scored.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return scored[a].map->id < scored[b].map->id; });
  for (size_t k = 0; k < order.size();) {
    Map& map = *scored[order[k]].map;
    MapLock lock(map.mutex);
    for (; k < order.size() && scored[order[k]].map.get() == &map; ++k) {
      const size_t i = order[k];
      Candidate& c = scored[i];
      if (c.keyframe->bad) continue;
      alive[i] = true;
      c.accumulated = c.score;
      double best = c.score;
      best_of_group[i] = static_cast<int>(i);
      for (KeyFrame* neighbour : c.keyframe->best_covisibles(10)) {
        auto it = index.find(neighbour->id);
        if (it == index.end()) continue;
        const Candidate& n = scored[it->second];
        c.accumulated += n.score;
        if (n.score > best) {
          best = n.score;
          best_of_group[i] = static_cast<int>(it->second);
        }
      }
    }
  }
  double best_accumulated = 0;
  for (size_t i = 0; i < scored.size(); ++i)
    if (alive[i]) best_accumulated = std::max(best_accumulated, scored[i].accumulated);
  const double min_to_retain = 0.75 * best_accumulated;
  std::vector<Candidate> out;
  std::vector<bool> taken(scored.size(), false);
  for (size_t i = 0; i < scored.size(); ++i) {
    if (!alive[i] || scored[i].accumulated <= min_to_retain) continue;
    const size_t b = static_cast<size_t>(best_of_group[i]);
    if (taken[b]) continue;
    taken[b] = true;
    Candidate c = scored[b];
    c.accumulated = scored[i].accumulated;
    out.push_back(std::move(c));
  }
  std::stable_sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) {
    if (a.accumulated != b.accumulated) return a.accumulated > b.accumulated;
    return a.keyframe->id < b.keyframe->id;
  });
  return out;
}

}  // namespace aie::slam
