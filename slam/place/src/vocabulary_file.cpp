// The binary vocabulary format (slam/place/README.md) and DBoW2's text format.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "aie/place/vocabulary.hpp"
#include "format.hpp"
#include "hamming.hpp"

namespace aie::place {

namespace {

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw VocabularyError(source + ": " + what);
}

// Where the serialised bytes go: a buffer, or only the running hash.
struct ByteSink {
  std::vector<uint8_t>& bytes;
  void put(const void* data, size_t size) {
    const auto* p = static_cast<const uint8_t*>(data);
    bytes.insert(bytes.end(), p, p + size);
  }
};
struct HashSink {
  uint64_t state = detail::kFnvOffsetBasis;
  void put(const void* data, size_t size) { state = detail::fnv1a64(static_cast<const uint8_t*>(data), size, state); }
};

template <class Sink>
void put_u32(Sink& sink, uint32_t v) {
  const uint8_t b[4] = {static_cast<uint8_t>(v), static_cast<uint8_t>(v >> 8), static_cast<uint8_t>(v >> 16),
                        static_cast<uint8_t>(v >> 24)};
  sink.put(b, 4);
}

uint32_t float_bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

// Everything before the hash field, in file order.
template <class Sink>
void write_content(const Vocabulary& v, Sink& sink) {
  sink.put(detail::kMagic, sizeof detail::kMagic);
  put_u32(sink, detail::kFormatVersion);
  put_u32(sink, detail::kDescriptorBits);
  put_u32(sink, static_cast<uint32_t>(v.branching()));
  put_u32(sink, static_cast<uint32_t>(v.levels()));
  put_u32(sink, static_cast<uint32_t>(v.weighting()));
  put_u32(sink, static_cast<uint32_t>(v.scoring()));
  put_u32(sink, static_cast<uint32_t>(v.node_count()));
  put_u32(sink, static_cast<uint32_t>(v.word_count()));
  for (NodeId i = 0; i < v.node_count(); ++i) put_u32(sink, i == kRootNode ? detail::kNoParent : v.parent(i));
  if (v.node_count() > 0) sink.put(v.descriptor(kRootNode), v.node_count() * kDescriptorBytes);
  for (WordId w = 0; w < v.word_count(); ++w) put_u32(sink, v.word_node(w));
  for (WordId w = 0; w < v.word_count(); ++w) put_u32(sink, float_bits(v.word_weight(w)));
}

uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
         static_cast<uint32_t>(p[3]) << 24;
}

uint64_t get_u64(const uint8_t* p) { return static_cast<uint64_t>(get_u32(p)) | static_cast<uint64_t>(get_u32(p + 4)) << 32; }

std::string hex(uint64_t v) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::vector<uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) fail(path, std::string("cannot open: ") + std::strerror(errno));
  const std::streamoff size = in.tellg();
  if (size < 0) fail(path, "cannot read it (not a regular file?)");
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (in.gcount() != size) fail(path, "read error");
  return bytes;
}

}  // namespace

namespace detail {
uint64_t content_hash(const Vocabulary& vocabulary) {
  HashSink sink;
  write_content(vocabulary, sink);
  return sink.state;
}
}  // namespace detail

std::vector<uint8_t> Vocabulary::serialize() const {
  if (empty()) throw std::logic_error("Vocabulary::serialize: the vocabulary is empty");
  std::vector<uint8_t> bytes;
  bytes.reserve(detail::kHeaderBytes + node_count() * (4 + kDescriptorBytes) + word_count() * 8 + detail::kHashBytes);
  ByteSink sink{bytes};
  write_content(*this, sink);
  const uint64_t h = detail::fnv1a64(bytes.data(), bytes.size());
  put_u32(sink, static_cast<uint32_t>(h));
  put_u32(sink, static_cast<uint32_t>(h >> 32));
  return bytes;
}

Vocabulary Vocabulary::deserialize(const std::vector<uint8_t>& bytes, const std::string& source) {
  const size_t size = bytes.size();
  if (size == 0) fail(source, "empty file");
  if (size < sizeof detail::kMagic || std::memcmp(bytes.data(), detail::kMagic, sizeof detail::kMagic) != 0) {
    if (size < sizeof detail::kMagic && std::memcmp(bytes.data(), detail::kMagic, size) == 0)
      fail(source, "truncated: " + std::to_string(size) + " bytes, shorter than the header");
    fail(source, "not an aie vocabulary file (no AIEVOCAB magic); DBoW2 text vocabularies load with load_text");
  }
  if (size < detail::kHeaderBytes + detail::kHashBytes)
    fail(source, "truncated: " + std::to_string(size) + " bytes, shorter than the header and hash");
  const uint8_t* p = bytes.data() + sizeof detail::kMagic;
  const uint32_t version = get_u32(p), bits = get_u32(p + 4);
  if (version != detail::kFormatVersion)
    fail(source, "format version " + std::to_string(version) + "; this build reads version " +
                     std::to_string(detail::kFormatVersion));
  if (bits != detail::kDescriptorBits)
    fail(source, std::to_string(bits) + "-bit descriptors; this build uses " + std::to_string(detail::kDescriptorBits));
  VocabularyTree tree;
  const uint32_t k = get_u32(p + 8), levels = get_u32(p + 12);
  if (k < 2 || k > static_cast<uint32_t>(detail::kMaxBranching))
    fail(source, "branching factor " + std::to_string(k) + " is outside [2, " + std::to_string(detail::kMaxBranching) + "]");
  if (levels < 1 || levels > static_cast<uint32_t>(detail::kMaxLevels))
    fail(source, "depth " + std::to_string(levels) + " is outside [1, " + std::to_string(detail::kMaxLevels) + "]");
  tree.branching = static_cast<int>(k);
  tree.levels = static_cast<int>(levels);
  tree.weighting = static_cast<Weighting>(get_u32(p + 16));
  tree.scoring = static_cast<Scoring>(get_u32(p + 20));
  const uint64_t nodes = get_u32(p + 24), words = get_u32(p + 28);
  const uint64_t expected =
      detail::kHeaderBytes + nodes * (4 + kDescriptorBytes) + words * (4 + 4) + detail::kHashBytes;
  if (size < expected)
    fail(source, "truncated: " + std::to_string(size) + " bytes, but " + std::to_string(nodes) + " nodes and " +
                     std::to_string(words) + " words need " + std::to_string(expected));
  if (size > expected)
    fail(source, std::to_string(size - expected) + " bytes after the end of the vocabulary (" + std::to_string(nodes) +
                     " nodes, " + std::to_string(words) + " words)");
  const uint64_t stored = get_u64(bytes.data() + size - detail::kHashBytes);
  const uint64_t computed = detail::fnv1a64(bytes.data(), size - detail::kHashBytes);
  if (stored != computed)
    fail(source, "corrupt: content hash " + hex(computed) + " does not match the stored " + hex(stored));

  p = bytes.data() + detail::kHeaderBytes;
  if (nodes > 0 && get_u32(p) != detail::kNoParent) fail(source, "the root's parent field is not 0xffffffff");
  tree.parents.resize(nodes);
  for (uint64_t i = 0; i < nodes; ++i, p += 4) tree.parents[i] = get_u32(p);
  tree.descriptors.assign(p, p + nodes * kDescriptorBytes);
  p += nodes * kDescriptorBytes;
  tree.word_nodes.resize(words);
  for (uint64_t w = 0; w < words; ++w, p += 4) tree.word_nodes[w] = get_u32(p);
  tree.word_weights.resize(words);
  for (uint64_t w = 0; w < words; ++w, p += 4) {
    const uint32_t u = get_u32(p);
    std::memcpy(&tree.word_weights[w], &u, 4);
  }
  // The bytes are what serialize() would write for this tree, so their hash is its content hash.
  Vocabulary vocabulary;
  vocabulary.build(std::move(tree), source);
  vocabulary.hash_ = computed;
  return vocabulary;
}

Vocabulary Vocabulary::load(const std::string& path) { return deserialize(read_file(path), path); }

void Vocabulary::save(const std::string& path) const {
  const std::vector<uint8_t> bytes = serialize();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) fail(path, std::string("cannot write: ") + std::strerror(errno));
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) fail(path, "write error");
}

namespace {

// A whitespace-separated number of a text line; false when there is none.
bool next_long(const char*& p, long& value) {
  char* end = nullptr;
  errno = 0;
  value = std::strtol(p, &end, 10);
  if (end == p || errno == ERANGE) return false;
  p = end;
  return true;
}

bool next_double(const char*& p, double& value) {
  char* end = nullptr;
  value = std::strtod(p, &end);
  if (end == p) return false;
  p = end;
  return true;
}

bool only_space(const char* p) {
  while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
  return *p == '\0';
}

}  // namespace

Vocabulary Vocabulary::load_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, std::string("cannot open: ") + std::strerror(errno));
  std::string line;
  size_t line_number = 0;
  auto fail_at = [&](const std::string& what) { fail(path + ":" + std::to_string(line_number), what); };

  VocabularyTree tree;
  bool have_header = false;
  std::vector<char> leaf_flags{0};
  while (std::getline(in, line)) {
    ++line_number;
    const char* p = line.c_str();
    if (only_space(p)) continue;
    if (!have_header) {
      long k = 0, levels = 0, scoring = 0, weighting = 0;
      if (!next_long(p, k) || !next_long(p, levels) || !next_long(p, scoring) || !next_long(p, weighting) ||
          !only_space(p))
        fail_at("the first line must be \"k L scoring weighting\" (four integers)");
      if (k < 2 || k > detail::kMaxBranching) fail_at("branching factor " + std::to_string(k) + " is out of range");
      if (levels < 1 || levels > detail::kMaxLevels) fail_at("depth " + std::to_string(levels) + " is out of range");
      if (scoring != 0) fail_at("scoring id " + std::to_string(scoring) + " is not implemented (only 0, L1)");
      if (weighting < 0 || weighting > 3) fail_at("unknown weighting id " + std::to_string(weighting));
      tree.branching = static_cast<int>(k);
      tree.levels = static_cast<int>(levels);
      tree.scoring = Scoring::kL1;
      tree.weighting = static_cast<Weighting>(weighting);
      tree.parents.push_back(detail::kNoParent);
      tree.descriptors.resize(kDescriptorBytes, 0);
      have_header = true;
      continue;
    }
    const size_t id = tree.parents.size();
    if (id >= detail::kMaxNodes) fail_at("more nodes than this reader allows");
    long parent = 0, is_leaf = 0;
    if (!next_long(p, parent) || !next_long(p, is_leaf))
      fail_at("a node line is \"parent is_leaf d0 ... d31 weight\"");
    if (parent < 0 || static_cast<size_t>(parent) >= id)
      fail_at("node " + std::to_string(id) + " has parent " + std::to_string(parent) + ", not an earlier node");
    if (is_leaf != 0 && is_leaf != 1) fail_at("is_leaf must be 0 or 1");
    if (leaf_flags[parent]) fail_at("node " + std::to_string(parent) + " is marked a leaf but has children");
    for (int b = 0; b < kDescriptorBytes; ++b) {
      long byte = 0;
      if (!next_long(p, byte)) fail_at("expected 32 descriptor bytes, got " + std::to_string(b));
      if (byte < 0 || byte > 255) fail_at("descriptor byte " + std::to_string(byte) + " is outside [0, 255]");
      tree.descriptors.push_back(static_cast<uint8_t>(byte));
    }
    double weight = 0;
    if (!next_double(p, weight) || !only_space(p)) fail_at("expected the node's weight after its 32 bytes");
    if (!std::isfinite(weight) || weight < 0) fail_at("the weight must be a finite number >= 0");
    tree.parents.push_back(static_cast<NodeId>(parent));
    leaf_flags.push_back(static_cast<char>(is_leaf));
    if (is_leaf) {
      tree.word_nodes.push_back(static_cast<NodeId>(id));
      tree.word_weights.push_back(static_cast<float>(weight));
    }
  }
  if (in.bad()) fail(path, "read error");
  if (!have_header) fail(path, "empty: no \"k L scoring weighting\" line");
  std::vector<char> has_children(tree.parents.size(), 0);
  for (size_t i = 1; i < tree.parents.size(); ++i) has_children[tree.parents[i]] = 1;
  for (size_t i = 1; i < tree.parents.size(); ++i)
    if (!leaf_flags[i] && !has_children[i]) fail(path, "node " + std::to_string(i) + " is marked inner but has no children");
  return Vocabulary(std::move(tree), path);
}

}  // namespace aie::place
