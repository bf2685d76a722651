#include "aie/place/vocabulary.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "format.hpp"
#include "hamming.hpp"

namespace aie::place {

namespace {

constexpr WordId kNoWord = std::numeric_limits<WordId>::max();

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw VocabularyError(source + ": " + what);
}

}  // namespace

double score(const BowVector& a, const BowVector& b) {
  // Over the common words only: for L1-normalised vectors,
  // 1 - |a - b|_1 / 2 = sum over common words of (|a_i| + |b_i| - |a_i - b_i|) / 2.
  double sum = 0;
  auto ia = a.begin(), ib = b.begin();
  while (ia != a.end() && ib != b.end()) {
    if (ia->first < ib->first) {
      ia = a.lower_bound(ib->first);
    } else if (ib->first < ia->first) {
      ib = b.lower_bound(ia->first);
    } else {
      const double va = ia->second, vb = ib->second;
      sum += std::fabs(va) + std::fabs(vb) - std::fabs(va - vb);
      ++ia;
      ++ib;
    }
  }
  return sum / 2;
}

Vocabulary::Vocabulary(VocabularyTree tree, const std::string& source) {
  build(std::move(tree), source);
  hash_ = detail::content_hash(*this);
}

void Vocabulary::build(VocabularyTree&& tree, const std::string& source) {
  if (tree.branching < 2 || tree.branching > detail::kMaxBranching)
    fail(source, "branching factor " + std::to_string(tree.branching) + " is outside [2, " +
                     std::to_string(detail::kMaxBranching) + "]");
  if (tree.levels < 1 || tree.levels > detail::kMaxLevels)
    fail(source, "depth " + std::to_string(tree.levels) + " is outside [1, " + std::to_string(detail::kMaxLevels) + "]");
  const auto weighting = static_cast<uint32_t>(tree.weighting);
  if (weighting > static_cast<uint32_t>(Weighting::kBinary))
    fail(source, "unknown weighting id " + std::to_string(weighting) + " (0 TF-IDF, 1 TF, 2 IDF, 3 binary)");
  if (tree.scoring != Scoring::kL1)
    fail(source, "scoring id " + std::to_string(static_cast<uint32_t>(tree.scoring)) +
                     " is not implemented (only 0, DBoW2's L1 score)");
  const size_t n = tree.parents.size();
  if (n < 2) fail(source, "a vocabulary needs a root and at least one word");
  if (n > detail::kMaxNodes) fail(source, std::to_string(n) + " nodes is more than this reader allows");
  if (tree.descriptors.size() != n * kDescriptorBytes)
    fail(source, std::to_string(tree.descriptors.size()) + " descriptor bytes for " + std::to_string(n) + " nodes");
  if (tree.word_weights.size() != tree.word_nodes.size())
    fail(source, std::to_string(tree.word_nodes.size()) + " words but " + std::to_string(tree.word_weights.size()) +
                     " weights");

  std::vector<uint32_t> child_count(n, 0);
  depths_.assign(n, 0);
  for (size_t i = 1; i < n; ++i) {
    const NodeId p = tree.parents[i];
    if (p >= i) fail(source, "node " + std::to_string(i) + " has parent " + std::to_string(p) + ", not an earlier node");
    if (++child_count[p] > static_cast<uint32_t>(tree.branching))
      fail(source, "node " + std::to_string(p) + " has more than " + std::to_string(tree.branching) + " children");
    depths_[i] = static_cast<uint8_t>(depths_[p] + 1);
    if (depths_[i] > tree.levels)
      fail(source, "node " + std::to_string(i) + " is deeper than the " + std::to_string(tree.levels) + " levels");
  }
  child_begin_.assign(n + 1, 0);
  for (size_t i = 0; i < n; ++i) child_begin_[i + 1] = child_begin_[i] + child_count[i];
  child_ids_.assign(n - 1, 0);
  std::vector<uint32_t> filled(child_begin_.begin(), child_begin_.end() - 1);
  for (size_t i = 1; i < n; ++i) child_ids_[filled[tree.parents[i]]++] = static_cast<NodeId>(i);

  leaf_words_.assign(n, kNoWord);
  size_t leaves = 0;
  for (size_t i = 1; i < n; ++i) leaves += child_count[i] == 0 ? 1 : 0;
  if (tree.word_nodes.size() != leaves)
    fail(source, std::to_string(tree.word_nodes.size()) + " words for " + std::to_string(leaves) + " leaves");
  for (size_t w = 0; w < tree.word_nodes.size(); ++w) {
    const NodeId node = tree.word_nodes[w];
    if (node >= n) fail(source, "word " + std::to_string(w) + " names node " + std::to_string(node) + ", out of range");
    if (node == kRootNode || child_count[node] != 0)
      fail(source, "word " + std::to_string(w) + " names node " + std::to_string(node) + ", which is not a leaf");
    if (leaf_words_[node] != kNoWord)
      fail(source, "words " + std::to_string(leaf_words_[node]) + " and " + std::to_string(w) + " share node " +
                       std::to_string(node));
    leaf_words_[node] = static_cast<WordId>(w);
    const float weight = tree.word_weights[w];
    if (!std::isfinite(weight) || weight < 0)
      fail(source, "word " + std::to_string(w) + " has weight " + std::to_string(weight) + ", not a finite value >= 0");
  }

  descriptors_.assign(n * 4, 0);
  std::memcpy(descriptors_.data(), tree.descriptors.data(), tree.descriptors.size());
  branching_ = tree.branching;
  levels_ = tree.levels;
  weighting_ = tree.weighting;
  scoring_ = tree.scoring;
  parents_ = std::move(tree.parents);
  parents_[0] = detail::kNoParent;
  word_nodes_ = std::move(tree.word_nodes);
  word_weights_ = std::move(tree.word_weights);
}

std::vector<NodeId> Vocabulary::children(NodeId node) const {
  if (node >= node_count()) throw std::out_of_range("Vocabulary::children: no node " + std::to_string(node));
  return {child_ids_.begin() + child_begin_[node], child_ids_.begin() + child_begin_[node + 1]};
}

const uint8_t* Vocabulary::descriptor(NodeId node) const {
  if (node >= node_count()) throw std::out_of_range("Vocabulary::descriptor: no node " + std::to_string(node));
  return reinterpret_cast<const uint8_t*>(&descriptors_[static_cast<size_t>(node) * 4]);
}

bool Vocabulary::is_leaf(NodeId node) const {
  if (node >= node_count()) throw std::out_of_range("Vocabulary::is_leaf: no node " + std::to_string(node));
  return child_begin_[node] == child_begin_[node + 1];
}

WordId Vocabulary::word_of_leaf(NodeId node) const {
  if (node >= node_count() || leaf_words_[node] == kNoWord)
    throw std::out_of_range("Vocabulary::word_of_leaf: node " + std::to_string(node) + " is not a leaf");
  return leaf_words_[node];
}

WordId Vocabulary::transform(const uint8_t* descriptor) const {
  NodeId unused;
  return transform(descriptor, 0, &unused);
}

WordId Vocabulary::transform(const uint8_t* descriptor, int levels_up, NodeId* node_at_depth) const {
  if (empty()) throw std::logic_error("Vocabulary::transform on an empty vocabulary");
  const detail::Bits256 query = detail::load_bits(descriptor);
  const int target_depth = std::max(0, levels_ - levels_up);
  NodeId node = kRootNode, at_depth = kRootNode;
  while (child_begin_[node] != child_begin_[node + 1]) {
    NodeId best = 0;
    int best_distance = std::numeric_limits<int>::max();
    for (uint32_t c = child_begin_[node]; c < child_begin_[node + 1]; ++c) {
      const NodeId child = child_ids_[c];
      const int d = detail::hamming(query.data(), &descriptors_[static_cast<size_t>(child) * 4]);
      if (d < best_distance) {
        best_distance = d;
        best = child;
      }
    }
    node = best;
    if (depths_[node] <= target_depth) at_depth = node;
  }
  if (node_at_depth != nullptr) *node_at_depth = at_depth;
  return leaf_words_[node];
}

BowVector Vocabulary::transform(const cv::Mat& descriptors) const {
  BowVector bow;
  FeatureVector unused;
  transform(descriptors, bow, unused, 0);
  return bow;
}

void Vocabulary::transform(const cv::Mat& descriptors, BowVector& bow, FeatureVector& features, int levels_up) const {
  bow.clear();
  features.clear();
  if (descriptors.empty() || empty()) return;
  if (descriptors.type() != CV_8UC1 || descriptors.cols != kDescriptorBytes)
    throw std::invalid_argument("Vocabulary::transform: descriptors must be N x 32 CV_8U, got " +
                                std::to_string(descriptors.rows) + " x " + std::to_string(descriptors.cols) +
                                " of type " + std::to_string(descriptors.type()));
  // TF (and TF-IDF) count every occurrence of a word; IDF and binary count a word once.
  const bool per_occurrence = weighting_ == Weighting::kTfIdf || weighting_ == Weighting::kTf;
  for (int i = 0; i < descriptors.rows; ++i) {
    NodeId node = kRootNode;
    const WordId word = transform(descriptors.ptr<uint8_t>(i), levels_up, &node);
    const double weight = word_weights_[word];
    if (!(weight > 0)) continue;
    if (per_occurrence)
      bow[word] += weight;
    else
      bow.emplace(word, weight);
    features[node].push_back(static_cast<unsigned int>(i));
  }
  double norm = 0;
  for (const auto& [word, value] : bow) norm += std::fabs(value);
  if (norm > 0)
    for (auto& [word, value] : bow) value /= norm;
}

VocabularyTree Vocabulary::tree() const {
  VocabularyTree t;
  t.branching = branching_;
  t.levels = levels_;
  t.weighting = weighting_;
  t.scoring = scoring_;
  t.parents = parents_;
  t.descriptors.resize(node_count() * kDescriptorBytes);
  if (!descriptors_.empty()) std::memcpy(t.descriptors.data(), descriptors_.data(), t.descriptors.size());
  t.word_nodes = word_nodes_;
  t.word_weights = word_weights_;
  return t;
}

}  // namespace aie::place
