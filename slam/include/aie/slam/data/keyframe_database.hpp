// The keyframe database of place recognition: an inverted index from
// vocabulary word to the keyframes of every map of the atlas that contain it
// (DBoW2's database as ORB-SLAM uses it). Local mapping adds a keyframe when
// it takes it and removes it when it culls it; tracking asks it for
// relocalisation candidates. Its own mutex is taken under a map's mutex
// (local mapping adds and removes while it holds the map), never the other
// way round: a query scores under it, then locks each candidate's map alone
// for the covisibility step.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "aie/place/vocabulary.hpp"
#include "aie/slam/data/frame.hpp"
#include "aie/slam/data/map_lock.hpp"
#include "aie/slam/thread_annotations.hpp"

namespace aie::slam {

class KeyFrame;
class Map;

// The words of a view's descriptors, with the direct index at kWordsLevelsUp.
std::shared_ptr<const ViewWords> compute_words(const aie::place::Vocabulary& vocabulary, const cv::Mat& descriptors);

class KeyFrameDatabase {
 public:
  struct Candidate {
    std::shared_ptr<Map> map;
    std::shared_ptr<KeyFrame> keyframe;
    std::shared_ptr<const ViewWords> words;
    double score = 0;        // L1 score against the query
    double accumulated = 0;  // its own score plus that of its covisible neighbours that also qualified
  };

  explicit KeyFrameDatabase(size_t word_count) : inverted_(word_count) {}

  // Indexes a keyframe of `map` under its words (a keyframe already there is replaced).
  void add(const std::shared_ptr<Map>& map, const std::shared_ptr<KeyFrame>& keyframe,
           std::shared_ptr<const ViewWords> words) AIE_EXCLUDES(mutex_);
  void erase(uint64_t keyframe_id) AIE_EXCLUDES(mutex_);
  size_t size() const AIE_EXCLUDES(mutex_);
  bool contains(uint64_t keyframe_id) const AIE_EXCLUDES(mutex_);

  // ORB-SLAM's relocalisation query over every map: the keyframes whose
  // shared words, relative to both vectors' sizes (n / sqrt(|view| |keyframe|),
  // where ORB-SLAM counts raw words), reach 80% of the best are scored;
  // each one's score is accumulated over its 10 best covisible neighbours
  // that also qualified, and the best-scored keyframe of every group within
  // 75% of the best accumulated score is returned, best first (ties by id).
  // Takes the candidates' map mutexes, so the caller must hold none.
  std::vector<Candidate> relocalisation_candidates(const aie::place::BowVector& bow) const
      AIE_EXCLUDES(mutex_, map_data);

  // ORB-SLAM's loop query: the same scoring and grouping, over the keyframes
  // of one map older than the query (ids below `before_id`: local mapping
  // indexes keyframes before the loop thread has seen them), leaving out
  // `excluded` (the query's covisible neighbours) and every keyframe scoring
  // below `min_score` (the least score of those neighbours). Takes that
  // map's mutex, so the caller must hold none.
  std::vector<Candidate> loop_candidates(uint64_t map_id, uint64_t before_id, const aie::place::BowVector& bow,
                                         const std::unordered_set<uint64_t>& excluded, double min_score) const
      AIE_EXCLUDES(mutex_, map_data);

  // Map merging's query: the same scoring and grouping over the keyframes of
  // every map but `map_id` (the query's), leaving out every keyframe scoring
  // below `min_score`. Takes those maps' mutexes, so the caller must hold none.
  std::vector<Candidate> merge_candidates(uint64_t map_id, const aie::place::BowVector& bow, double min_score) const
      AIE_EXCLUDES(mutex_, map_data);

  // The keyframes of map `from_map_id` are now `into`'s (a merge).
  void reassign(uint64_t from_map_id, const std::shared_ptr<Map>& into) AIE_EXCLUDES(mutex_);

 private:
  struct Entry {
    std::shared_ptr<Map> map;
    std::shared_ptr<KeyFrame> keyframe;
    std::shared_ptr<const ViewWords> words;
  };
  void erase_locked(uint64_t keyframe_id) AIE_REQUIRES(mutex_);
  // The keyframes that `eligible` lets through and that share enough words
  // with the view (80% of the best, relative to both sizes), scored.
  std::vector<Candidate> score_shared_words(const aie::place::BowVector& bow,
                                            const std::function<bool(const Entry&)>& eligible, double min_score) const
      AIE_EXCLUDES(mutex_);
  // Each candidate's score accumulated over its 10 best covisible neighbours
  // among the scored; the best of every group within 75% of the best
  // accumulated score, best first. Locks each candidate's map in turn.
  std::vector<Candidate> best_of_covisible_groups(std::vector<Candidate> scored) const AIE_EXCLUDES(mutex_, map_data);

  mutable Mutex mutex_;
  std::vector<std::vector<uint64_t>> inverted_ AIE_GUARDED_BY(mutex_);  // word -> keyframe ids
  std::unordered_map<uint64_t, Entry> entries_ AIE_GUARDED_BY(mutex_);
};

}  // namespace aie::slam
