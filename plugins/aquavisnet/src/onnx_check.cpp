#include "onnx_check.hpp"

#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <vector>

#include "aie/aquavisnet/model.hpp"

namespace aie::aquavisnet {
namespace {

// The Protobuf wire format, read by hand: no generated code (the plugin is
// unloaded and loaded again, and a generated file registers itself once per
// process), and every byte goes through code the fuzzer sees.
struct Unreadable : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct Wrong : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum Wire { kVarint = 0, kFixed64 = 1, kBytes = 2, kFixed32 = 5 };

struct Field {
  uint32_t number = 0;
  int wire = 0;
  uint64_t value = 0;           // kVarint, kFixed32, kFixed64
  const uint8_t* data = nullptr;  // kBytes
  size_t size = 0;
};

class Reader {
 public:
  Reader(const uint8_t* p, size_t n, const char* what) : p_(p), end_(p + n), what_(what) {}
  bool done() const { return p_ == end_; }

  Field next() {
    Field f;
    const uint64_t key = varint();
    f.number = static_cast<uint32_t>(key >> 3);
    f.wire = static_cast<int>(key & 7);
    if (key >> 3 == 0 || key >> 3 > 536870911u) fail("a field number out of range");
    switch (f.wire) {
      case kVarint: f.value = varint(); break;
      case kFixed64: f.value = fixed(8); break;
      case kFixed32: f.value = fixed(4); break;
      case kBytes: {
        const uint64_t n = varint();
        if (n > static_cast<uint64_t>(end_ - p_)) fail("a length beyond its end");
        f.data = p_;
        f.size = static_cast<size_t>(n);
        p_ += n;
        break;
      }
      default: fail("wire type " + std::to_string(f.wire));
    }
    return f;
  }

 private:
  uint64_t varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ == end_) fail("a truncated number");
      const uint8_t b = *p_++;
      v |= static_cast<uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    fail("a number longer than 10 bytes");
  }
  uint64_t fixed(int n) {
    if (end_ - p_ < n) fail("a truncated number");
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<uint64_t>(p_[i]) << (8 * i);
    p_ += n;
    return v;
  }
  [[noreturn]] void fail(const std::string& what) const { throw Unreadable(std::string(what_) + " holds " + what); }

  const uint8_t* p_;
  const uint8_t* end_;
  const char* what_;
};

// A known field must come with the wire type its schema gives it.
void want(const Field& f, int wire, const char* msg, const char* field) {
  if (f.wire != wire)
    throw Unreadable(std::string(msg) + "." + field + " has wire type " + std::to_string(f.wire) + " instead of " +
                     std::to_string(wire));
}

std::string text(const Field& f) { return std::string(reinterpret_cast<const char*>(f.data), f.size); }

// A repeated integer field, packed or not.
void add_ints(const Field& f, std::vector<int64_t>& out, const char* msg, const char* field) {
  if (f.wire == kVarint) {
    out.push_back(static_cast<int64_t>(f.value));
  } else if (f.wire == kBytes) {
    // A packed run: bare varints, no keys.
    const uint8_t* p = f.data;
    const uint8_t* end = f.data + f.size;
    while (p != end) {
      uint64_t v = 0;
      int shift = 0;
      for (;;) {
        if (p == end || shift >= 64) throw Unreadable(std::string(msg) + "." + field + " holds a truncated number");
        const uint8_t b = *p++;
        v |= static_cast<uint64_t>(b & 0x7f) << shift;
        shift += 7;
        if (!(b & 0x80)) break;
      }
      out.push_back(static_cast<int64_t>(v));
    }
  } else {
    want(f, kVarint, msg, field);
  }
}

// The number of values in a repeated float (or double) field, packed or not.
size_t count_fixed(const Field& f, int wire, size_t width, const char* msg, const char* field) {
  if (f.wire == wire) return 1;
  want(f, kBytes, msg, field);
  if (f.size % width != 0) throw Unreadable(std::string(msg) + "." + field + " holds a truncated number");
  return f.size / width;
}

// The number of varints in a repeated integer field, packed or not.
size_t count_varints(const Field& f, const char* msg, const char* field) {
  std::vector<int64_t> v;
  add_ints(f, v, msg, field);
  return v.size();
}

struct Tensor {
  std::string name;
  std::vector<int64_t> dims;
  int64_t data_type = 0;
  std::optional<size_t> raw_bytes;
  size_t floats = 0;
  bool other_data = false;  // int32/int64/string/double/uint64 data, segments
  bool external = false;
};

Tensor read_tensor(const Field& in) {
  Tensor t;
  Reader r(in.data, in.size, "a TensorProto");
  while (!r.done()) {
    const Field f = r.next();
    switch (f.number) {
      case 1: add_ints(f, t.dims, "TensorProto", "dims"); break;
      case 2: want(f, kVarint, "TensorProto", "data_type"); t.data_type = static_cast<int64_t>(f.value); break;
      case 3: t.other_data = true; break;  // segment
      case 4: t.floats += count_fixed(f, kFixed32, 4, "TensorProto", "float_data"); break;
      case 5: case 7: case 11: t.other_data = t.other_data || count_varints(f, "TensorProto", "data") > 0; break;
      case 6: t.other_data = true; break;
      case 8: want(f, kBytes, "TensorProto", "name"); t.name = text(f); break;
      case 9: want(f, kBytes, "TensorProto", "raw_data"); t.raw_bytes = f.size; break;
      case 10: t.other_data = t.other_data || count_fixed(f, kFixed64, 8, "TensorProto", "double_data") > 0; break;
      case 13: t.external = true; break;
      case 14: want(f, kVarint, "TensorProto", "data_location"); t.external = t.external || f.value != 0; break;
      default: break;
    }
  }
  return t;
}

struct Attribute {
  std::string name;
  std::optional<int64_t> type;
  std::optional<float> f;
  std::optional<int64_t> i;
  std::vector<int64_t> ints;
  bool has_ints = false;
  bool other = false;  // a string, tensor, graph or list of them, floats
};

Attribute read_attribute(const Field& in) {
  Attribute a;
  Reader r(in.data, in.size, "an AttributeProto");
  while (!r.done()) {
    const Field f = r.next();
    switch (f.number) {
      case 1: want(f, kBytes, "AttributeProto", "name"); a.name = text(f); break;
      case 2: {
        want(f, kFixed32, "AttributeProto", "f");
        const uint32_t bits = static_cast<uint32_t>(f.value);
        float v;
        std::memcpy(&v, &bits, sizeof v);
        a.f = v;
        break;
      }
      case 3: want(f, kVarint, "AttributeProto", "i"); a.i = static_cast<int64_t>(f.value); break;
      case 8: add_ints(f, a.ints, "AttributeProto", "ints"); a.has_ints = true; break;
      case 20: want(f, kVarint, "AttributeProto", "type"); a.type = static_cast<int64_t>(f.value); break;
      case 13: case 21: break;  // doc_string, ref_attr_name
      default: a.other = true; break;
    }
  }
  return a;
}

struct Node {
  std::vector<std::string> inputs, outputs;
  std::string name, op, domain;
  std::vector<Attribute> attributes;
};

Node read_node(const Field& in) {
  Node n;
  Reader r(in.data, in.size, "a NodeProto");
  while (!r.done()) {
    const Field f = r.next();
    switch (f.number) {
      case 1: want(f, kBytes, "NodeProto", "input"); n.inputs.push_back(text(f)); break;
      case 2: want(f, kBytes, "NodeProto", "output"); n.outputs.push_back(text(f)); break;
      case 3: want(f, kBytes, "NodeProto", "name"); n.name = text(f); break;
      case 4: want(f, kBytes, "NodeProto", "op_type"); n.op = text(f); break;
      case 5: want(f, kBytes, "NodeProto", "attribute"); n.attributes.push_back(read_attribute(f)); break;
      case 7: want(f, kBytes, "NodeProto", "domain"); n.domain = text(f); break;
      default: break;
    }
  }
  return n;
}

// A graph input or output: its name, and for the input what it declares.
struct Value {
  std::string name;
  int types = 0, tensor_types = 0, shapes = 0;
  bool not_tensor = false;
  std::optional<int64_t> elem_type;
  std::vector<std::optional<int64_t>> dims;  // nullopt: a dim_param (or nothing)
};

void read_shape(const Field& in, Value& v) {
  Reader r(in.data, in.size, "a TensorShapeProto");
  while (!r.done()) {
    const Field f = r.next();
    if (f.number != 1) continue;
    want(f, kBytes, "TensorShapeProto", "dim");
    std::optional<int64_t> d;
    Reader dr(f.data, f.size, "a TensorShapeProto.Dimension");
    while (!dr.done()) {
      const Field g = dr.next();
      if (g.number == 1) {
        want(g, kVarint, "Dimension", "dim_value");
        d = static_cast<int64_t>(g.value);
      } else if (g.number == 2) {
        want(g, kBytes, "Dimension", "dim_param");
        d.reset();  // the oneof's last member wins
      }
    }
    v.dims.push_back(d);
  }
}

Value read_value(const Field& in) {
  Value v;
  Reader r(in.data, in.size, "a ValueInfoProto");
  while (!r.done()) {
    const Field f = r.next();
    if (f.number == 1) {
      want(f, kBytes, "ValueInfoProto", "name");
      v.name = text(f);
    } else if (f.number == 2) {
      want(f, kBytes, "ValueInfoProto", "type");
      ++v.types;
      Reader tr(f.data, f.size, "a TypeProto");
      while (!tr.done()) {
        const Field g = tr.next();
        if (g.number == 6) continue;  // denotation
        if (g.number != 1) {
          v.not_tensor = true;
          continue;
        }
        want(g, kBytes, "TypeProto", "tensor_type");
        ++v.tensor_types;
        Reader ttr(g.data, g.size, "a TypeProto.Tensor");
        while (!ttr.done()) {
          const Field h = ttr.next();
          if (h.number == 1) {
            want(h, kVarint, "TypeProto.Tensor", "elem_type");
            v.elem_type = static_cast<int64_t>(h.value);
          } else if (h.number == 2) {
            want(h, kBytes, "TypeProto.Tensor", "shape");
            ++v.shapes;
            read_shape(h, v);
          }
        }
      }
    }
  }
  return v;
}

struct Graph {
  std::vector<Node> nodes;
  std::vector<Tensor> initializers;
  std::vector<Value> inputs, outputs;
  bool sparse = false;
};

Graph read_graph(const Field& in) {
  Graph g;
  Reader r(in.data, in.size, "the GraphProto");
  while (!r.done()) {
    const Field f = r.next();
    switch (f.number) {
      case 1: want(f, kBytes, "GraphProto", "node"); g.nodes.push_back(read_node(f)); break;
      case 5: want(f, kBytes, "GraphProto", "initializer"); g.initializers.push_back(read_tensor(f)); break;
      case 11: want(f, kBytes, "GraphProto", "input"); g.inputs.push_back(read_value(f)); break;
      case 12: want(f, kBytes, "GraphProto", "output"); g.outputs.push_back(read_value(f)); break;
      case 15: g.sparse = true; break;
      default: break;
    }
  }
  return g;
}

// --- the checks --------------------------------------------------------

std::string dims_text(const std::vector<int64_t>& d) {
  std::string s = "[";
  for (size_t i = 0; i < d.size(); ++i) s += (i ? "," : "") + std::to_string(d[i]);
  return s + "]";
}

void check_tensor(const Tensor& t) {
  const std::string what = "initializer '" + t.name + "'";
  if (t.name.empty()) throw Wrong("an initializer has no name");
  if (t.external) throw Wrong(what + " keeps its data in another file");
  if (t.data_type != 1) throw Wrong(what + " has ONNX data type " + std::to_string(t.data_type) + ", not FLOAT (1)");
  if (t.other_data) throw Wrong(what + " holds data in a field other than raw_data or float_data");
  uint64_t n = 1;
  for (const int64_t d : t.dims) {
    if (d < 1 || d > (int64_t{1} << 31)) throw Wrong(what + " has the dimension " + std::to_string(d));
    n *= static_cast<uint64_t>(d);
    if (n > (uint64_t{1} << 31)) throw Wrong(what + " has more than 2^31 values");
  }
  if (t.raw_bytes && t.floats > 0) throw Wrong(what + " holds both raw_data and float_data");
  const uint64_t held = t.raw_bytes ? *t.raw_bytes : t.floats * 4;
  if (held != n * 4)
    throw Wrong(what + " holds " + std::to_string(held) + " bytes for its shape " + dims_text(t.dims) + " (" +
                std::to_string(n * 4) + " bytes of float)");
}

class NodeCheck {
 public:
  NodeCheck(const Node& n, size_t index, const std::map<std::string, const Tensor*>& inits)
      : n_(n), inits_(inits), what_("node " + std::to_string(index) + " (" + n.op + " '" + n.name + "')") {}

  [[noreturn]] void wrong(const std::string& s) const { throw Wrong(what_ + " " + s); }

  void inputs(size_t lo, size_t hi) const {
    if (n_.inputs.size() < lo || n_.inputs.size() > hi)
      wrong("has " + std::to_string(n_.inputs.size()) + " inputs, " + n_.op + " takes " + std::to_string(lo) +
            (lo == hi ? "" : " to " + std::to_string(hi)));
  }
  // Input i is an initializer of the given rank(s).
  const Tensor& weight(size_t i, size_t rank_lo, size_t rank_hi) const {
    const auto it = inits_.find(n_.inputs[i]);
    if (it == inits_.end()) wrong("takes input " + std::to_string(i) + " '" + n_.inputs[i] + "' that is no initializer");
    const Tensor& t = *it->second;
    if (t.dims.size() < rank_lo || t.dims.size() > rank_hi)
      wrong("takes input " + std::to_string(i) + " '" + t.name + "' of shape " + dims_text(t.dims));
    return t;
  }
  void data_input() const {
    if (inits_.count(n_.inputs[0])) wrong("takes the initializer '" + n_.inputs[0] + "' as its data input");
  }

  // Attributes: each known once, of the type the op gives it.
  const Attribute* attr(const std::string& name) const {
    const Attribute* found = nullptr;
    for (const auto& a : n_.attributes)
      if (a.name == name) found = &a;
    return found;
  }
  void only(std::initializer_list<const char*> names) const {
    std::set<std::string> seen;
    for (const auto& a : n_.attributes) {
      bool known = false;
      for (const char* k : names) known = known || a.name == k;
      if (!known) wrong("has the attribute '" + a.name + "', which " + n_.op + " in AquaVisNet does not take");
      if (!seen.insert(a.name).second) wrong("has the attribute '" + a.name + "' twice");
    }
  }
  std::optional<int64_t> int_attr(const char* name, int64_t lo, int64_t hi) const {
    const Attribute* a = attr(name);
    if (!a) return std::nullopt;
    if (a->other || a->has_ints || a->f || !a->i || (a->type && *a->type != 2))
      wrong("has an attribute '" + std::string(name) + "' that is not one integer");
    if (*a->i < lo || *a->i > hi)
      wrong("has " + std::string(name) + " = " + std::to_string(*a->i) + ", outside [" + std::to_string(lo) + ", " +
            std::to_string(hi) + "]");
    return a->i;
  }
  std::optional<std::vector<int64_t>> ints_attr(const char* name, size_t count, int64_t lo, int64_t hi) const {
    const Attribute* a = attr(name);
    if (!a) return std::nullopt;
    if (a->other || a->i || a->f || (a->type && *a->type != 7))
      wrong("has an attribute '" + std::string(name) + "' that is not a list of integers");
    if (a->ints.size() != count)
      wrong("has " + std::string(name) + " " + dims_text(a->ints) + ", not " + std::to_string(count) + " values");
    for (const int64_t v : a->ints)
      if (v < lo || v > hi)
        wrong("has " + std::string(name) + " " + dims_text(a->ints) + ", a value outside [" + std::to_string(lo) +
              ", " + std::to_string(hi) + "]");
    return a->ints;
  }
  void float_attr(const char* name) const {
    const Attribute* a = attr(name);
    if (!a) return;
    if (a->other || a->i || a->has_ints || !a->f || (a->type && *a->type != 1))
      wrong("has an attribute '" + std::string(name) + "' that is not one number");
    if (!std::isfinite(*a->f)) wrong("has a non-finite " + std::string(name));
  }

  // The window of a Conv or MaxPool: kernel_shape given (OpenCV 4.6 refuses
  // a Conv without it anyway, and the pads are held to it), strides, and pads
  // no wider than the window, so that no layer grows the image.
  std::vector<int64_t> window(int64_t max_pad_num, int64_t max_pad_den) const {
    const auto k = ints_attr("kernel_shape", 2, 1, kInputSize);
    if (!k) wrong("has no kernel_shape");
    ints_attr("strides", 2, 1, kInputSize);
    if (const auto pads = ints_attr("pads", 4, 0, kInputSize))
      for (size_t i = 0; i < 4; ++i)
        if ((*pads)[i] * max_pad_den > (*k)[i % 2] * max_pad_num)
          wrong("has pads " + dims_text(*pads) + " wider than its kernel " + dims_text(*k) + " allows");
    return *k;
  }

 private:
  const Node& n_;
  const std::map<std::string, const Tensor*>& inits_;
  std::string what_;
};

void check_node(const Node& n, size_t index, const std::map<std::string, const Tensor*>& inits) {
  const NodeCheck c(n, index, inits);
  if (!n.domain.empty() && n.domain != "ai.onnx") c.wrong("is from the operator domain '" + n.domain + "'");
  if (n.outputs.size() != 1) c.wrong("has " + std::to_string(n.outputs.size()) + " outputs, not 1");
  if (n.op == "Conv") {
    c.inputs(2, 3);
    c.data_input();
    c.only({"kernel_shape", "strides", "pads", "dilations", "group"});
    const Tensor& w = c.weight(1, 4, 4);
    const auto k = c.window(1, 1);
    if (k[0] != w.dims[2] || k[1] != w.dims[3])
      c.wrong("has kernel_shape " + dims_text(k) + " and weights of shape " + dims_text(w.dims));
    if (n.inputs.size() == 3) {
      const Tensor& b = c.weight(2, 1, 1);
      if (b.dims[0] != w.dims[0]) c.wrong("has " + std::to_string(b.dims[0]) + " biases for " +
                                          std::to_string(w.dims[0]) + " filters");
    }
    c.ints_attr("dilations", 2, 1, 1);
    const auto group = c.int_attr("group", 1, w.dims[0]);
    if (group && w.dims[0] % *group != 0) c.wrong("has " + std::to_string(w.dims[0]) + " filters in " +
                                                  std::to_string(*group) + " groups");
  } else if (n.op == "MaxPool") {
    c.inputs(1, 1);
    c.data_input();
    c.only({"kernel_shape", "strides", "pads", "ceil_mode", "dilations", "storage_order"});
    c.window(1, 2);  // at most half the window, as PyTorch requires
    c.int_attr("ceil_mode", 0, 1);
    c.int_attr("storage_order", 0, 0);
    c.ints_attr("dilations", 2, 1, 1);
  } else if (n.op == "Relu") {
    c.inputs(1, 1);
    c.data_input();
    c.only({});
  } else if (n.op == "Flatten") {
    c.inputs(1, 1);
    c.data_input();
    c.only({"axis"});
    c.int_attr("axis", 1, 1);  // batch kept, the rest flat
  } else if (n.op == "Gemm") {
    c.inputs(2, 3);
    c.data_input();
    c.only({"alpha", "beta", "transA", "transB"});
    c.weight(1, 2, 2);
    if (n.inputs.size() == 3) c.weight(2, 1, 2);
    c.float_attr("alpha");
    c.float_attr("beta");
    c.int_attr("transA", 0, 0);
    c.int_attr("transB", 0, 1);
  } else if (n.op == "Softmax") {
    c.inputs(1, 1);
    c.data_input();
    c.only({"axis"});
    const auto axis = c.int_attr("axis", -1, 1);
    if (axis && *axis == 0) c.wrong("has axis = 0 (the batch)");
  } else {
    c.wrong("is not one of AquaVisNet's operators (Conv, Relu, MaxPool, Flatten, Gemm, Softmax)");
  }
}

void check_graph(const Graph& g) {
  if (g.sparse) throw Wrong("the graph holds sparse initializers");
  if (g.nodes.empty()) throw Wrong("the graph has no nodes");
  if (g.nodes.size() > static_cast<size_t>(kMaxNodes))
    throw Wrong("the graph has " + std::to_string(g.nodes.size()) + " nodes; AquaVisNet has 11 (at most " +
                std::to_string(kMaxNodes) + " are read)");
  std::map<std::string, const Tensor*> inits;
  for (const auto& t : g.initializers) {
    check_tensor(t);
    if (!inits.emplace(t.name, &t).second) throw Wrong("two initializers are named '" + t.name + "'");
  }
  // The one input that is no initializer is the image.
  const Value* image = nullptr;
  std::set<std::string> defined;
  for (const auto& v : g.inputs) {
    if (v.name.empty()) throw Wrong("a graph input has no name");
    if (!defined.insert(v.name).second) throw Wrong("two graph inputs are named '" + v.name + "'");
    if (inits.count(v.name)) continue;
    if (image) throw Wrong("the graph has the inputs '" + image->name + "' and '" + v.name + "'; AquaVisNet has one");
    image = &v;
  }
  if (!image) throw Wrong("the graph has no input");
  const std::string in = "the input '" + image->name + "'";
  if (image->types > 1 || image->tensor_types > 1 || image->shapes > 1) throw Wrong(in + " declares its type twice");
  if (image->not_tensor) throw Wrong(in + " is not a tensor");
  if (image->elem_type && *image->elem_type != 1)
    throw Wrong(in + " has element type " + std::to_string(*image->elem_type) + ", not FLOAT (1)");
  if (image->shapes == 1) {
    const int64_t want[] = {0, kInputChannels, kInputSize, kInputSize};
    if (image->dims.size() != 4) throw Wrong(in + " has " + std::to_string(image->dims.size()) + " dimensions, not 4");
    for (size_t i = 0; i < 4; ++i) {
      const auto& d = image->dims[i];
      if (d && (i == 0 ? *d < 1 : *d != want[i]))
        throw Wrong(in + " has " + std::to_string(*d) + " in dimension " + std::to_string(i) +
                    "; AquaVisNet takes [N,3,128,128]");
    }
  }
  for (const auto& t : g.initializers) defined.insert(t.name);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const Node& n = g.nodes[i];
    check_node(n, i, inits);
    for (const auto& name : n.inputs)
      if (!defined.count(name))
        throw Wrong("node " + std::to_string(i) + " (" + n.op + ") reads '" + name +
                    "', which no graph input, initializer or earlier node gives");
    if (n.outputs[0].empty() || !defined.insert(n.outputs[0]).second)
      throw Wrong("node " + std::to_string(i) + " (" + n.op + ") gives '" + n.outputs[0] +
                  "', a name already taken or empty");
  }
  if (g.outputs.size() != 1)
    throw Wrong("the graph has " + std::to_string(g.outputs.size()) + " outputs; AquaVisNet has one");
  bool produced = false;
  for (const auto& n : g.nodes) produced = produced || n.outputs[0] == g.outputs[0].name;
  if (!produced) throw Wrong("the graph output '" + g.outputs[0].name + "' is given by no node");
}

}  // namespace

std::string onnx_shape_problem(const uint8_t* bytes, size_t size, bool& readable) {
  readable = true;
  try {
    if (size == 0) throw Unreadable("the file is empty");
    std::optional<Field> graph;
    Reader r(bytes, size, "the ModelProto");
    while (!r.done()) {
      const Field f = r.next();
      if (f.number == 7) {
        want(f, kBytes, "ModelProto", "graph");
        if (graph) throw Unreadable("the ModelProto holds two graphs");
        graph = f;
      } else if (f.number == 8 || f.number == 14) {
        // opset_import, metadata_props: well-formed messages (OpenCV reads them).
        want(f, kBytes, "ModelProto", f.number == 8 ? "opset_import" : "metadata_props");
        Reader sub(f.data, f.size, f.number == 8 ? "an OperatorSetIdProto" : "a StringStringEntryProto");
        while (!sub.done()) sub.next();
      }
    }
    if (!graph) throw Unreadable("no graph");
    const Graph g = read_graph(*graph);
    check_graph(g);
    return {};
  } catch (const Unreadable& e) {
    readable = false;
    return e.what();
  } catch (const Wrong& e) {
    return e.what();
  }
}

}  // namespace aie::aquavisnet
