// A bag-of-binary-words vocabulary for 256-bit ORB descriptors, in the
// manner of DBoW2 (Galvez-Lopez and Tardos 2012): a tree of k-majority
// clusters under Hamming distance, TF-IDF word weights and the L1 score.
// It works on descriptor matrices only, so the SLAM core and tools can use it
// without sharing any frame or keyframe type.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace aie::place {

using WordId = uint32_t;
using NodeId = uint32_t;

// Word id -> weight, ascending ids; transform() makes its weights sum to 1.
using BowVector = std::map<WordId, double>;
// Node id at the direct index's level -> indices (ascending) of the
// descriptors whose words lie under that node: the candidates a BoW matcher
// compares, instead of all pairs.
using FeatureVector = std::map<NodeId, std::vector<unsigned int>>;

// DBoW2's ids, so that its text files read as written.
enum class Weighting : uint32_t { kTfIdf = 0, kTf = 1, kIdf = 2, kBinary = 3 };
enum class Scoring : uint32_t { kL1 = 0 };  // the only scoring implemented

inline constexpr int kDescriptorBytes = 32;  // rows of N x 32 CV_8U matrices
inline constexpr NodeId kRootNode = 0;

// Every failure to read a vocabulary file; what() names the file.
class VocabularyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// L1 score of DBoW2, 1 - |a - b|_1 / 2, of L1-normalised vectors: 1 for the
// same words in the same shares, 0 for no word in common.
double score(const BowVector& a, const BowVector& b);

// The parts a vocabulary is made of, as a trainer or a file reader has them.
struct VocabularyTree {
  int branching = 10;             // k: at most this many children per node
  int levels = 5;                 // L: leaves are at most this deep (the root is depth 0)
  Weighting weighting = Weighting::kTfIdf;
  Scoring scoring = Scoring::kL1;
  std::vector<NodeId> parents;    // per node; parents[0] is the root's, unused; parents[i] < i
  std::vector<uint8_t> descriptors;  // kDescriptorBytes per node (the root's ignored)
  std::vector<NodeId> word_nodes;    // word id -> its leaf node
  std::vector<float> word_weights;   // word id -> weight (IDF for TF-IDF)
};

class Vocabulary {
 public:
  Vocabulary() = default;  // empty: no words, transform() gives empty vectors
  // Checks the tree (ids in range, parents before children, at most k
  // children, depth at most L, every leaf exactly one word); throws
  // VocabularyError that starts with `source` otherwise.
  explicit Vocabulary(VocabularyTree tree, const std::string& source = "vocabulary");

  // The binary format of slam/place/README.md; throws VocabularyError naming
  // the file for a missing, foreign, other-version, truncated or corrupt file.
  static Vocabulary load(const std::string& path);
  // DBoW2's text format (ORB-SLAM's ORBvoc.txt): a line "k L scoring weighting",
  // then one line per node after the root: "parent is_leaf d0 ... d31 weight".
  static Vocabulary load_text(const std::string& path);
  // Throws VocabularyError when the file cannot be written.
  void save(const std::string& path) const;
  // The bytes save() writes; `source` names them in load errors.
  std::vector<uint8_t> serialize() const;
  static Vocabulary deserialize(const std::vector<uint8_t>& bytes, const std::string& source);

  bool empty() const { return word_weights_.empty(); }
  int branching() const { return branching_; }
  int levels() const { return levels_; }
  Weighting weighting() const { return weighting_; }
  Scoring scoring() const { return scoring_; }
  size_t node_count() const { return parents_.size(); }
  size_t word_count() const { return word_weights_.size(); }
  // FNV-1a 64 of the serialised vocabulary: its identity, the same however
  // it was loaded, for a map file to record which vocabulary its words are of.
  uint64_t hash() const { return hash_; }

  NodeId parent(NodeId node) const { return parents_.at(node); }
  std::vector<NodeId> children(NodeId node) const;
  const uint8_t* descriptor(NodeId node) const;  // kDescriptorBytes bytes
  int depth(NodeId node) const { return depths_.at(node); }
  bool is_leaf(NodeId node) const;
  WordId word_of_leaf(NodeId node) const;  // throws std::out_of_range for an inner node
  NodeId word_node(WordId word) const { return word_nodes_.at(word); }
  float word_weight(WordId word) const { return word_weights_.at(word); }

  // The word of one descriptor (kDescriptorBytes bytes): the leaf reached by
  // descending to the nearest child at every level. With node_at_depth, also
  // the node on that path at depth max(0, L - levels_up), or the leaf where
  // the path ends higher up. The vocabulary must not be empty.
  WordId transform(const uint8_t* descriptor) const;
  WordId transform(const uint8_t* descriptor, int levels_up, NodeId* node_at_depth) const;
  // descriptors: N x 32 CV_8U. Words of weight 0 are left out (and so are
  // their descriptors from the feature vector).
  BowVector transform(const cv::Mat& descriptors) const;
  void transform(const cv::Mat& descriptors, BowVector& bow, FeatureVector& features, int levels_up) const;
  double score(const BowVector& a, const BowVector& b) const { return aie::place::score(a, b); }

  // The parts, e.g. to inspect a vocabulary or write it in another format.
  VocabularyTree tree() const;

 private:
  void build(VocabularyTree&& tree, const std::string& source);  // the checks and indexes, not the hash

  int branching_ = 0, levels_ = 0;
  Weighting weighting_ = Weighting::kTfIdf;
  Scoring scoring_ = Scoring::kL1;
  std::vector<NodeId> parents_;
  std::vector<uint64_t> descriptors_;   // 4 words per node, for popcount distances
  std::vector<uint32_t> child_begin_;   // node -> first index in child_ids_ (node_count + 1 entries)
  std::vector<NodeId> child_ids_;
  std::vector<uint8_t> depths_;
  std::vector<WordId> leaf_words_;      // node -> word, kNoWord for inner nodes
  std::vector<NodeId> word_nodes_;
  std::vector<float> word_weights_;
  uint64_t hash_ = 0;
};

}  // namespace aie::place
