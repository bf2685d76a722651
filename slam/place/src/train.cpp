#include "aie/place/train.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>

#include "format.hpp"
#include "hamming.hpp"

namespace aie::place {

namespace {

using detail::Bits256;

// splitmix64: a small generator whose output is the same on every platform,
// which std::uniform_int_distribution does not promise.
struct Rng {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  uint64_t below(uint64_t n) { return next() % n; }  // n is far below 2^64: the bias is negligible
};

struct Cluster {
  Bits256 centre;
  std::vector<uint32_t> members;
};

// Bitwise majority of the members (ties give 1, as DBoW2's ORB mean does).
Bits256 majority(const std::vector<Bits256>& all, const std::vector<uint32_t>& members) {
  uint32_t counts[256] = {};
  for (uint32_t m : members) {
    const Bits256& d = all[m];
    for (int w = 0; w < 4; ++w) {
      const uint64_t x = d[w];
      for (int b = 0; b < 64; ++b) counts[w * 64 + b] += static_cast<uint32_t>((x >> b) & 1u);
    }
  }
  Bits256 centre{};
  const auto n = static_cast<uint32_t>(members.size());
  for (int bit = 0; bit < 256; ++bit)
    if (2 * counts[bit] >= n) centre[bit / 64] |= uint64_t{1} << (bit % 64);
  return centre;
}

// One node's split into at most k clusters: k-means++ seeding (D^2 under
// Hamming distance), then k-majority rounds until the assignment settles.
// Fewer clusters come back where the members have fewer distinct values.
std::vector<Cluster> split(const std::vector<Bits256>& all, const std::vector<uint32_t>& members, int k,
                           int max_iterations, uint64_t seed) {
  const size_t n = members.size();
  std::vector<Cluster> clusters;
  if (n <= static_cast<size_t>(k)) {
    // One cluster per distinct descriptor.
    for (uint32_t m : members) {
      auto same = std::find_if(clusters.begin(), clusters.end(), [&](const Cluster& c) { return c.centre == all[m]; });
      if (same == clusters.end())
        clusters.push_back({all[m], {m}});
      else
        same->members.push_back(m);
    }
    return clusters;
  }

  // Greedy k-means++: of a few D^2-sampled candidates, the one that lowers
  // the sum of squared distances most, so that two seeds rarely land in one
  // true cluster (plain k-means++ often does, and k-majority cannot undo it).
  Rng rng{seed};
  const int trials = 2 + static_cast<int>(std::log(k));  // scikit-learn's k-means++ count
  std::vector<Bits256> centres{all[members[rng.below(n)]]};
  std::vector<uint32_t> nearest(n), candidate_nearest(n), best_nearest(n);
  for (size_t i = 0; i < n; ++i) nearest[i] = static_cast<uint32_t>(detail::hamming(all[members[i]].data(), centres[0].data()));
  while (centres.size() < static_cast<size_t>(k)) {
    uint64_t total = 0;
    for (uint32_t d : nearest) total += uint64_t{d} * d;
    if (total == 0) break;
    uint64_t best_total = UINT64_MAX;
    size_t best = 0;
    for (int t = 0; t < trials; ++t) {
      const uint64_t pick = rng.below(total);
      uint64_t sum = 0;
      size_t chosen = n - 1;
      for (size_t i = 0; i < n; ++i) {
        sum += uint64_t{nearest[i]} * nearest[i];
        if (sum > pick) {
          chosen = i;
          break;
        }
      }
      const uint64_t* candidate = all[members[chosen]].data();
      uint64_t candidate_total = 0;
      for (size_t i = 0; i < n; ++i) {
        candidate_nearest[i] = std::min(nearest[i], static_cast<uint32_t>(detail::hamming(all[members[i]].data(), candidate)));
        candidate_total += uint64_t{candidate_nearest[i]} * candidate_nearest[i];
      }
      if (candidate_total < best_total) {
        best_total = candidate_total;
        best = chosen;
        best_nearest.swap(candidate_nearest);
      }
    }
    centres.push_back(all[members[best]]);
    nearest.swap(best_nearest);
  }

  const size_t c_count = centres.size();
  std::vector<uint32_t> assignment(n, UINT32_MAX);
  std::vector<std::vector<uint32_t>> groups(c_count);
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    bool changed = false;
    for (auto& g : groups) g.clear();
    for (size_t i = 0; i < n; ++i) {
      const uint64_t* d = all[members[i]].data();
      uint32_t best = 0;
      int best_distance = detail::hamming(d, centres[0].data());
      for (size_t c = 1; c < c_count; ++c) {
        const int distance = detail::hamming(d, centres[c].data());
        if (distance < best_distance) {
          best_distance = distance;
          best = static_cast<uint32_t>(c);
        }
      }
      changed = changed || assignment[i] != best;
      assignment[i] = best;
      groups[best].push_back(members[i]);
    }
    if (!changed) break;
    for (size_t c = 0; c < c_count; ++c)
      if (!groups[c].empty()) centres[c] = majority(all, groups[c]);
  }
  for (size_t c = 0; c < c_count; ++c)
    if (!groups[c].empty()) clusters.push_back({centres[c], std::move(groups[c])});
  return clusters;
}

// Runs task(i) for i in [0, count) on `threads` threads; which thread runs
// which i does not change any result, each i writes only its own slot.
template <class Task>
void parallel_for(size_t count, int threads, const Task& task) {
  const size_t workers = std::min<size_t>(static_cast<size_t>(std::max(1, threads)), count);
  if (workers <= 1) {
    for (size_t i = 0; i < count; ++i) task(i);
    return;
  }
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next++; i < count; i = next++) task(i);
  };
  std::vector<std::thread> pool;
  for (size_t w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

uint64_t node_seed(uint64_t seed, NodeId node) {
  Rng mix{seed ^ (uint64_t{node} * 0xd1342543de82ef95ull)};
  return mix.next();
}

void check(const std::vector<cv::Mat>& sets, const TrainingParams& p) {
  if (p.branching < 2 || p.branching > 64)
    throw std::invalid_argument("train_vocabulary: branching " + std::to_string(p.branching) + " is outside [2, 64]");
  if (p.levels < 1 || p.levels > 8)
    throw std::invalid_argument("train_vocabulary: levels " + std::to_string(p.levels) + " is outside [1, 8]");
  if (static_cast<uint32_t>(p.weighting) > static_cast<uint32_t>(Weighting::kBinary))
    throw std::invalid_argument("train_vocabulary: unknown weighting");
  if (p.max_iterations < 1) throw std::invalid_argument("train_vocabulary: max_iterations must be >= 1");
  if (p.threads < 0) throw std::invalid_argument("train_vocabulary: threads must be >= 0");
  size_t total = 0;
  for (size_t i = 0; i < sets.size(); ++i) {
    const cv::Mat& m = sets[i];
    if (m.empty()) continue;
    if (m.type() != CV_8UC1 || m.cols != kDescriptorBytes)
      throw std::invalid_argument("train_vocabulary: descriptor set " + std::to_string(i) + " is not N x 32 CV_8U");
    total += static_cast<size_t>(m.rows);
  }
  if (total == 0) throw std::invalid_argument("train_vocabulary: no descriptors to train on");
  if (total >= UINT32_MAX) throw std::invalid_argument("train_vocabulary: more than 2^32 - 1 descriptors");
}

}  // namespace

Vocabulary train_vocabulary(const std::vector<cv::Mat>& descriptor_sets, const TrainingParams& params) {
  check(descriptor_sets, params);
  const int threads = params.threads > 0 ? params.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int steps = params.levels + 1;

  std::vector<Bits256> all;
  for (const cv::Mat& m : descriptor_sets)
    for (int r = 0; r < m.rows; ++r) all.push_back(detail::load_bits(m.ptr<uint8_t>(r)));

  VocabularyTree tree;
  tree.branching = params.branching;
  tree.levels = params.levels;
  tree.weighting = params.weighting;
  tree.scoring = Scoring::kL1;
  tree.parents.push_back(detail::kNoParent);
  tree.descriptors.assign(kDescriptorBytes, 0);

  // Level by level, so that node ids (and so each node's seed) do not depend
  // on the order in which threads finish.
  struct Pending {
    NodeId node;
    std::vector<uint32_t> members;
  };
  std::vector<Pending> level(1);
  level[0].node = kRootNode;
  level[0].members.resize(all.size());
  for (uint32_t i = 0; i < all.size(); ++i) level[0].members[i] = i;
  for (int depth = 0; depth < params.levels && !level.empty(); ++depth) {
    std::vector<std::vector<Cluster>> splits(level.size());
    parallel_for(level.size(), threads, [&](size_t j) {
      splits[j] = split(all, level[j].members, params.branching, params.max_iterations,
                        node_seed(params.seed, level[j].node));
    });
    std::vector<Pending> next;
    for (size_t j = 0; j < level.size(); ++j) {
      // One cluster of identical descriptors: the node stays a leaf, except
      // the root, which needs a word under it.
      if (splits[j].size() <= 1 && level[j].node != kRootNode) continue;
      for (Cluster& c : splits[j]) {
        const auto id = static_cast<NodeId>(tree.parents.size());
        tree.parents.push_back(level[j].node);
        const size_t at = tree.descriptors.size();
        tree.descriptors.resize(at + kDescriptorBytes);
        std::memcpy(&tree.descriptors[at], c.centre.data(), kDescriptorBytes);
        if (depth + 1 < params.levels && c.members.size() > 1) next.push_back({id, std::move(c.members)});
      }
    }
    level = std::move(next);
    if (params.progress) params.progress(depth + 1, steps);
  }

  std::vector<char> has_children(tree.parents.size(), 0);
  for (size_t i = 1; i < tree.parents.size(); ++i) has_children[tree.parents[i]] = 1;
  for (size_t i = 1; i < tree.parents.size(); ++i)
    if (!has_children[i]) tree.word_nodes.push_back(static_cast<NodeId>(i));
  tree.word_weights.assign(tree.word_nodes.size(), 1.0f);

  if (params.weighting == Weighting::kTfIdf || params.weighting == Weighting::kIdf) {
    // IDF from the training images: log(N / n_i), n_i the images with word i.
    const Vocabulary unweighted(tree, "training");
    std::vector<std::vector<WordId>> words_of(descriptor_sets.size());
    parallel_for(descriptor_sets.size(), threads, [&](size_t i) {
      const cv::Mat& m = descriptor_sets[i];
      std::vector<WordId>& words = words_of[i];
      for (int r = 0; r < m.rows; ++r) words.push_back(unweighted.transform(m.ptr<uint8_t>(r)));
      std::sort(words.begin(), words.end());
      words.erase(std::unique(words.begin(), words.end()), words.end());
    });
    std::vector<uint32_t> n_i(tree.word_nodes.size(), 0);
    for (const auto& words : words_of)
      for (WordId w : words) ++n_i[w];
    const double n = static_cast<double>(descriptor_sets.size());
    for (size_t w = 0; w < n_i.size(); ++w)
      tree.word_weights[w] = n_i[w] > 0 ? static_cast<float>(std::log(n / n_i[w])) : 0.0f;
  }
  if (params.progress) params.progress(steps, steps);
  return Vocabulary(std::move(tree), "training");
}

}  // namespace aie::place
