// The vocabulary: training, transform, scoring and its two file formats.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "aie/place/train.hpp"
#include "aie/place/vocabulary.hpp"
#include "place_testing.hpp"

namespace aie::place {
namespace {

using test::clustered_set;
using test::random_descriptors;

std::string temp_path(const std::string& name) {
  return (::testing::TempDir() + "aie-place-" + std::to_string(::getpid()) + "-" + name);
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// A vocabulary over random descriptors, with more words than an image has
// features (as a real one), trained once for the tests that need some vocabulary.
const Vocabulary& small_vocabulary() {
  static const Vocabulary vocabulary = [] {
    std::mt19937 rng(11);
    std::vector<cv::Mat> images;
    for (int i = 0; i < 8; ++i) images.push_back(random_descriptors(60, rng));
    TrainingParams p;
    p.branching = 4;
    p.levels = 4;
    p.seed = 3;
    return train_vocabulary(images, p);
  }();
  return vocabulary;
}

void expect_same_tree(const Vocabulary& a, const Vocabulary& b) {
  const VocabularyTree ta = a.tree(), tb = b.tree();
  EXPECT_EQ(ta.branching, tb.branching);
  EXPECT_EQ(ta.levels, tb.levels);
  EXPECT_EQ(ta.weighting, tb.weighting);
  EXPECT_EQ(ta.parents, tb.parents);
  EXPECT_EQ(ta.descriptors, tb.descriptors);
  EXPECT_EQ(ta.word_nodes, tb.word_nodes);
  EXPECT_EQ(ta.word_weights, tb.word_weights);
  EXPECT_EQ(a.hash(), b.hash());
}

TEST(Training, FirstLevelNodesSeparateTheClusters) {
  std::mt19937 rng(1);
  const cv::Mat centres = random_descriptors(10, rng);
  std::vector<std::vector<int>> members(6, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9});
  const auto set = clustered_set(centres, members, 20, 8, rng);
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    TrainingParams p;
    p.levels = 2;
    p.seed = seed;
    const Vocabulary v = train_vocabulary(set.images, p);
    EXPECT_EQ(v.branching(), 10);
    EXPECT_EQ(v.levels(), 2);
    EXPECT_EQ(v.children(kRootNode).size(), 10u) << "seed " << seed;

    std::vector<std::set<NodeId>> nodes_of_cluster(10);
    for (size_t i = 0; i < set.images.size(); ++i)
      for (int r = 0; r < set.images[i].rows; ++r) {
        NodeId node = 0;
        v.transform(set.images[i].ptr<uint8_t>(r), 1, &node);
        EXPECT_EQ(v.depth(node), 1);
        nodes_of_cluster[set.labels[i][r]].insert(node);
      }
    std::set<NodeId> all;
    for (const auto& nodes : nodes_of_cluster) {
      EXPECT_EQ(nodes.size(), 1u) << "seed " << seed << ": a cluster is split between first-level nodes";
      all.insert(nodes.begin(), nodes.end());
    }
    EXPECT_EQ(all.size(), 10u) << "seed " << seed << ": two clusters share a first-level node";
  }
}

TEST(Training, TheSameSeedGivesTheSameTreeOnAnyThreadCount) {
  std::mt19937 rng(2);
  std::vector<cv::Mat> images;
  for (int i = 0; i < 6; ++i) images.push_back(random_descriptors(400, rng));
  TrainingParams p;
  p.levels = 3;
  p.seed = 9;
  p.threads = 1;
  const Vocabulary one = train_vocabulary(images, p);
  p.threads = 2;
  expect_same_tree(one, train_vocabulary(images, p));
  p.seed = 10;
  EXPECT_NE(one.hash(), train_vocabulary(images, p).hash()) << "the seed does not reach the clustering";
}

TEST(Training, LeavesHoldAtMostTheirShareAndEveryLeafIsAWord) {
  const Vocabulary& v = small_vocabulary();
  size_t leaves = 0;
  for (NodeId n = 1; n < v.node_count(); ++n) {
    EXPECT_LE(v.children(n).size(), 4u);
    EXPECT_LE(v.depth(n), 4);
    if (v.is_leaf(n)) {
      ++leaves;
      EXPECT_EQ(v.word_node(v.word_of_leaf(n)), n);
    }
  }
  EXPECT_EQ(leaves, v.word_count());
  EXPECT_GT(v.word_count(), 16u);
}

TEST(Training, IdfIsTheLogOfImagesOverImagesWithTheWord) {
  std::mt19937 rng(3);
  const cv::Mat centres = random_descriptors(10, rng);
  // Exact copies, so that each centre is one word: centre 0 in all 4 images,
  // 1 in 3, 2-4 in 2, 5-9 in 1.
  const std::vector<std::vector<int>> members = {{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, {0, 1, 2, 3, 4}, {0, 1}, {0}};
  const auto set = clustered_set(centres, members, 1, 0, rng);
  TrainingParams p;
  p.levels = 1;
  const Vocabulary v = train_vocabulary(set.images, p);
  ASSERT_EQ(v.word_count(), 10u);
  auto weight_of = [&](int c) { return v.word_weight(v.transform(centres.ptr<uint8_t>(c))); };
  EXPECT_FLOAT_EQ(weight_of(0), 0.0f);
  EXPECT_FLOAT_EQ(weight_of(1), static_cast<float>(std::log(4.0 / 3.0)));
  for (int c = 2; c <= 4; ++c) EXPECT_FLOAT_EQ(weight_of(c), static_cast<float>(std::log(2.0)));
  for (int c = 5; c <= 9; ++c) EXPECT_FLOAT_EQ(weight_of(c), static_cast<float>(std::log(4.0)));

  // TF-IDF: a word counts once per occurrence; a word of weight 0 is left out.
  cv::Mat frame;
  frame.push_back(centres.row(5));
  frame.push_back(centres.row(5));
  frame.push_back(centres.row(6));
  frame.push_back(centres.row(0));
  BowVector bow;
  FeatureVector features;
  v.transform(frame, bow, features, 1);
  ASSERT_EQ(bow.size(), 2u);
  const WordId w5 = v.transform(centres.ptr<uint8_t>(5)), w6 = v.transform(centres.ptr<uint8_t>(6));
  EXPECT_NEAR(bow[w5], 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(bow[w6], 1.0 / 3.0, 1e-12);
  // levels_up = L: every descriptor falls under the root.
  ASSERT_EQ(features.size(), 1u);
  EXPECT_EQ(features.begin()->first, kRootNode);
  EXPECT_EQ(features.begin()->second, (std::vector<unsigned int>{0, 1, 2}));
}

TEST(Training, RefusesWhatItCannotTrainOn) {
  TrainingParams p;
  EXPECT_THROW(train_vocabulary({}, p), std::invalid_argument);
  EXPECT_THROW(train_vocabulary({cv::Mat()}, p), std::invalid_argument);
  EXPECT_THROW(train_vocabulary({cv::Mat(3, 16, CV_8U, cv::Scalar(1))}, p), std::invalid_argument);
  p.branching = 1;
  std::mt19937 rng(4);
  EXPECT_THROW(train_vocabulary({random_descriptors(10, rng)}, p), std::invalid_argument);
}

TEST(Transform, FeatureVectorGroupsTheDescriptorsByTheirNodeAtTheLevel) {
  const Vocabulary& v = small_vocabulary();
  std::mt19937 rng(5);
  const cv::Mat frame = random_descriptors(200, rng);
  BowVector bow;
  FeatureVector features;
  v.transform(frame, bow, features, 1);
  double sum = 0;
  for (const auto& [word, value] : bow) {
    EXPECT_GT(value, 0);
    sum += value;
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  std::set<unsigned int> seen;
  for (const auto& [node, indices] : features) {
    for (unsigned int i : indices) {
      EXPECT_TRUE(seen.insert(i).second) << "descriptor " << i << " is under two nodes";
      NodeId at = 0;
      const WordId word = v.transform(frame.ptr<uint8_t>(static_cast<int>(i)), 1, &at);
      EXPECT_EQ(at, node);
      EXPECT_EQ(bow.count(word), 1u);
      // The node is the word's ancestor at depth L - 1, or the word's own leaf where that is shallower.
      NodeId up = v.word_node(word);
      while (v.depth(up) > v.levels() - 1) up = v.parent(up);
      EXPECT_EQ(up, node);
    }
  }
  EXPECT_EQ(v.transform(frame), bow);
}

TEST(Score, IsOneForTheSameWordsAndZeroForNoneInCommon) {
  const BowVector a = {{1, 0.5}, {2, 0.5}}, b = {{2, 0.5}, {3, 0.5}}, c = {{7, 1.0}};
  EXPECT_DOUBLE_EQ(score(a, a), 1.0);
  EXPECT_DOUBLE_EQ(score(a, b), 0.5);  // 1 - (0.5 + 0 + 0.5) / 2
  EXPECT_DOUBLE_EQ(score(a, c), 0.0);
  EXPECT_DOUBLE_EQ(score(a, {}), 0.0);

  const Vocabulary& v = small_vocabulary();
  std::mt19937 rng(6);
  const cv::Mat frame = random_descriptors(300, rng), other = random_descriptors(300, rng);
  const BowVector fa = v.transform(frame), fb = v.transform(other);
  EXPECT_NEAR(v.score(fa, fa), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(v.score(fa, fb), v.score(fb, fa));
  EXPECT_GE(v.score(fa, fb), 0.0);
  EXPECT_LT(v.score(fa, fb), 1.0);
}

TEST(VocabularyFile, RoundTripKeepsTheTreeTheHashAndTheWords) {
  const Vocabulary& v = small_vocabulary();
  const std::string path = temp_path("round-trip.aievoc");
  v.save(path);
  const Vocabulary loaded = Vocabulary::load(path);
  expect_same_tree(v, loaded);
  EXPECT_EQ(loaded.serialize(), v.serialize());
  EXPECT_EQ(Vocabulary(loaded.tree()).hash(), loaded.hash());
  std::mt19937 rng(7);
  const cv::Mat frame = random_descriptors(500, rng);
  BowVector b1, b2;
  FeatureVector f1, f2;
  v.transform(frame, b1, f1, 2);
  loaded.transform(frame, b2, f2, 2);
  EXPECT_EQ(b1, b2);
  EXPECT_EQ(f1, f2);
  std::remove(path.c_str());
}

// The message of the VocabularyError that loading `path` throws; "" when none.
std::string load_error(const std::string& path) {
  try {
    Vocabulary::load(path);
  } catch (const VocabularyError& e) {
    return e.what();
  }
  return "";
}

std::string deserialize_error(const std::vector<uint8_t>& bytes) {
  try {
    Vocabulary::deserialize(bytes, "edited.aievoc");
  } catch (const VocabularyError& e) {
    return e.what();
  }
  return "";
}

TEST(VocabularyFile, RefusesMissingForeignAndOtherVersionFilesNamingThem) {
  const std::string missing = temp_path("no-such.aievoc");
  EXPECT_NE(load_error(missing).find(missing + ": cannot open"), std::string::npos) << load_error(missing);

  const std::string foreign = temp_path("foreign.aievoc");
  write_bytes(foreign, std::vector<uint8_t>(200, 'x'));
  EXPECT_NE(load_error(foreign).find(foreign + ": not an aie vocabulary"), std::string::npos) << load_error(foreign);

  std::vector<uint8_t> bytes = small_vocabulary().serialize();
  const std::string other_version = temp_path("version.aievoc");
  test::put_u32(bytes, 8, 2);
  test::reseal(bytes);
  write_bytes(other_version, bytes);
  EXPECT_NE(load_error(other_version).find(other_version + ": format version 2"), std::string::npos)
      << load_error(other_version);

  const std::string empty = temp_path("empty.aievoc");
  write_bytes(empty, {});
  EXPECT_NE(load_error(empty).find(empty + ": empty file"), std::string::npos) << load_error(empty);
  for (const auto& p : {foreign, other_version, empty}) std::remove(p.c_str());
}

TEST(VocabularyFile, RefusesEveryTruncationAndTrailingBytes) {
  const std::vector<uint8_t> bytes = small_vocabulary().serialize();
  const std::string path = temp_path("truncated.aievoc");
  for (size_t size : {size_t{1}, size_t{7}, size_t{8}, size_t{39}, size_t{47}, bytes.size() / 2, bytes.size() - 1}) {
    write_bytes(path, std::vector<uint8_t>(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(size)));
    const std::string error = load_error(path);
    EXPECT_NE(error.find(path + ": truncated"), std::string::npos) << size << " bytes: " << error;
  }
  for (size_t size = 1; size < bytes.size(); size += 7)
    EXPECT_NE(deserialize_error(std::vector<uint8_t>(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(size))),
              "")
        << size << " bytes load";
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_NE(deserialize_error(longer).find("1 bytes after the end"), std::string::npos) << deserialize_error(longer);
  std::remove(path.c_str());
}

TEST(VocabularyFile, RefusesAFlippedBitAnywhere) {
  const std::vector<uint8_t> bytes = small_vocabulary().serialize();
  for (size_t at = 0; at < bytes.size(); ++at) {
    std::vector<uint8_t> flipped = bytes;
    flipped[at] ^= 0x10;
    const std::string error = deserialize_error(flipped);
    ASSERT_EQ(error.rfind("edited.aievoc: ", 0), 0u) << "byte " << at << ": " << error;
  }
  // The same as a file: the hash catches a flipped descriptor bit.
  std::vector<uint8_t> flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x01;
  const std::string path = temp_path("flipped.aievoc");
  write_bytes(path, flipped);
  EXPECT_NE(load_error(path).find(path + ": corrupt: content hash"), std::string::npos) << load_error(path);
  std::remove(path.c_str());
}

TEST(VocabularyFile, RefusesOutOfRangeIdsBehindAValidHash) {
  const Vocabulary& v = small_vocabulary();
  const std::vector<uint8_t> bytes = v.serialize();
  const size_t parents = 40, word_nodes = parents + v.node_count() * (4 + 32);
  auto edited = [&](size_t at, uint32_t value) {
    std::vector<uint8_t> b = bytes;
    test::put_u32(b, at, value);
    test::reseal(b);
    return deserialize_error(b);
  };
  EXPECT_NE(edited(parents + 4 * 5, 999999).find("node 5 has parent 999999"), std::string::npos);
  EXPECT_NE(edited(parents + 4 * 5, 5).find("not an earlier node"), std::string::npos);
  EXPECT_NE(edited(word_nodes, 999999).find("word 0 names node 999999, out of range"), std::string::npos);
  EXPECT_NE(edited(word_nodes, 1).find("which is not a leaf"), std::string::npos);
  EXPECT_NE(edited(word_nodes + 4, v.word_node(0)).find("share node"), std::string::npos);
  EXPECT_NE(edited(16, 1).find("branching factor 1"), std::string::npos);
  EXPECT_NE(edited(28, 4).find("scoring id 4 is not implemented"), std::string::npos);
  const size_t weights = word_nodes + 4 * v.word_count();
  EXPECT_NE(edited(weights, 0x7fc00000u).find("word 0 has weight"), std::string::npos);  // NaN
}

TEST(TextFormat, ReadsDbow2NodesAndWords) {
  auto bytes_line = [](int parent, int leaf, const std::vector<int>& set_bytes, double weight) {
    std::vector<int> d(32, 0);
    for (size_t i = 0; i + 1 < set_bytes.size(); i += 2) d[set_bytes[i]] = set_bytes[i + 1];
    std::string line = std::to_string(parent) + " " + std::to_string(leaf);
    for (int b : d) line += " " + std::to_string(b);
    char w[32];
    std::snprintf(w, sizeof w, " %g\n", weight);
    return line + w;
  };
  const std::string path = temp_path("tiny.txt");
  {
    std::ofstream out(path);
    out << "2 2  0 0\n"
        << bytes_line(0, 0, {}, 0) << bytes_line(0, 0, {0, 255, 1, 255, 2, 255}, 0)  // nodes 1, 2
        << bytes_line(1, 1, {5, 1}, 0.5) << bytes_line(1, 1, {31, 255}, 0.75)        // 3, 4: words 0, 1
        << bytes_line(2, 1, {0, 255, 1, 255}, 1.5) << bytes_line(2, 1, {0, 255, 1, 255, 2, 255, 3, 255}, 2.5);
  }
  const Vocabulary v = Vocabulary::load_text(path);
  EXPECT_EQ(v.branching(), 2);
  EXPECT_EQ(v.levels(), 2);
  EXPECT_EQ(v.weighting(), Weighting::kTfIdf);
  ASSERT_EQ(v.node_count(), 7u);
  ASSERT_EQ(v.word_count(), 4u);
  EXPECT_EQ(v.children(kRootNode), (std::vector<NodeId>{1, 2}));
  EXPECT_EQ(v.children(2), (std::vector<NodeId>{5, 6}));
  EXPECT_EQ(v.word_node(1), 4u);
  EXPECT_FLOAT_EQ(v.word_weight(1), 0.75f);
  EXPECT_EQ(v.descriptor(4)[31], 255);
  uint8_t query[32] = {};
  query[31] = 0xfe;  // nearest node 1, then node 4
  EXPECT_EQ(v.transform(query), 1u);
  query[0] = query[1] = query[2] = query[3] = 0xff;  // nearest node 2, then node 6
  EXPECT_EQ(v.transform(query), 3u);
  // In the binary format it is the same vocabulary.
  EXPECT_EQ(Vocabulary::deserialize(v.serialize(), "copy").hash(), v.hash());

  auto text_error = [&](const std::string& text) {
    {
      std::ofstream out(path);
      out << text;
    }
    try {
      Vocabulary::load_text(path);
    } catch (const VocabularyError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(text_error("").find(path + ": empty"), std::string::npos);
  EXPECT_NE(text_error("10 6\n").find(path + ":1: the first line"), std::string::npos);
  EXPECT_NE(text_error("2 2 0 0\n" + bytes_line(3, 1, {}, 0)).find(path + ":2: node 1 has parent 3"),
            std::string::npos);
  EXPECT_NE(text_error("2 2 0 0\n0 1 1 2 3\n").find(path + ":2: expected 32 descriptor bytes, got 3"),
            std::string::npos);
  EXPECT_NE(text_error("2 2 0 0\n" + bytes_line(0, 1, {}, 1) + bytes_line(1, 1, {}, 1)).find("marked a leaf"),
            std::string::npos);
  EXPECT_NE(text_error("2 2 0 0\n" + bytes_line(0, 0, {}, 1)).find("marked inner but has no children"),
            std::string::npos);
  EXPECT_NE(text_error("2 2 3 0\n").find("scoring id 3"), std::string::npos);
  std::remove(path.c_str());
}

TEST(ShippedVocabulary, LoadsWithTheHashItWasShippedWith) {
  const std::string path = AIE_SHIPPED_VOCABULARY;
  std::ifstream probe(path);
  ASSERT_TRUE(probe.good()) << path << " is missing; slam/place/README.md says how to make it";
  const Vocabulary v = Vocabulary::load(path);
  EXPECT_EQ(v.branching(), 10);
  EXPECT_EQ(v.levels(), 5);
  EXPECT_EQ(v.weighting(), Weighting::kTfIdf);
  EXPECT_GT(v.word_count(), 50000u);
  // A map records this hash as the identity of its words; a retrained file changes it here and in the README.
  EXPECT_EQ(v.hash(), 0xcc680b31d3331efcull) << std::hex << v.hash();
}

}  // namespace
}  // namespace aie::place
