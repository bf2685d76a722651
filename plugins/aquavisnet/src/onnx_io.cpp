#include "aie/aquavisnet/onnx_io.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "aie/aquavisnet/model.hpp"
#include "aie_onnx_subset.pb.h"

namespace aie::aquavisnet {
namespace onnx = aie::onnx_subset;

namespace {

constexpr int64_t kOpset = 11;  // OpenCV 4.6's importer and every runtime read it

std::string dims_text(const std::vector<int64_t>& d) {
  std::ostringstream o;
  o << '[';
  for (size_t i = 0; i < d.size(); ++i) o << (i ? "," : "") << d[i];
  o << ']';
  return o.str();
}

void check_tensor(const char* name, const WeightTensor& t, const std::vector<int64_t>& want) {
  if (t.dims != want)
    throw std::invalid_argument(std::string("aquavisnet weights: ") + name + " has shape " + dims_text(t.dims) +
                                ", Table 1 wants " + dims_text(want));
  size_t n = 1;
  for (auto d : want) n *= static_cast<size_t>(d);
  if (t.values.size() != n)
    throw std::invalid_argument(std::string("aquavisnet weights: ") + name + " holds " +
                                std::to_string(t.values.size()) + " values for shape " + dims_text(want));
  for (float v : t.values)
    if (!std::isfinite(v)) throw std::invalid_argument(std::string("aquavisnet weights: ") + name + " holds a non-finite value");
}

void add_initializer(onnx::GraphProto& g, const std::string& name, const WeightTensor& t) {
  auto* init = g.add_initializer();
  init->set_name(name);
  for (auto d : t.dims) init->add_dims(d);
  // float32 only: OpenCV 4.6 refuses FLOAT16 initializers ("Unsupported data type: FLOAT16").
  init->set_data_type(onnx::TensorProto::FLOAT);
  init->set_raw_data(std::string(reinterpret_cast<const char*>(t.values.data()), t.values.size() * sizeof(float)));
}

void add_ints(onnx::NodeProto& n, const std::string& name, std::initializer_list<int64_t> v) {
  auto* a = n.add_attribute();
  a->set_name(name);
  a->set_type(onnx::AttributeProto::INTS);
  for (auto x : v) a->add_ints(x);
}

void add_int(onnx::NodeProto& n, const std::string& name, int64_t v) {
  auto* a = n.add_attribute();
  a->set_name(name);
  a->set_type(onnx::AttributeProto::INT);
  a->set_i(v);
}

onnx::NodeProto& add_node(onnx::GraphProto& g, const std::string& op, std::initializer_list<std::string> in,
                          const std::string& out) {
  auto* n = g.add_node();
  n->set_op_type(op);
  n->set_name(out);
  for (const auto& s : in) n->add_input(s);
  n->add_output(out);
  return *n;
}

void add_maxpool(onnx::GraphProto& g, const std::string& in, const std::string& out, bool ceil_mode) {
  auto& n = add_node(g, "MaxPool", {in}, out);
  add_ints(n, "kernel_shape", {2, 2});
  add_ints(n, "strides", {2, 2});
  // Explicit pads and ceil_mode pin the floor rounding (61 -> 30); without
  // them some importers fall back to their own default.
  add_ints(n, "pads", {0, 0, 0, 0});
  add_int(n, "ceil_mode", ceil_mode ? 1 : 0);
}

void add_value_info(google::protobuf::RepeatedPtrField<onnx::ValueInfoProto>* list, const std::string& name,
                    std::initializer_list<int64_t> dims, const std::string& batch_param) {
  auto* v = list->Add();
  v->set_name(name);
  auto* tt = v->mutable_type()->mutable_tensor_type();
  tt->set_elem_type(onnx::TensorProto::FLOAT);
  bool first = true;
  for (auto d : dims) {
    auto* dim = tt->mutable_shape()->add_dim();
    if (first && !batch_param.empty())
      dim->set_dim_param(batch_param);
    else
      dim->set_dim_value(d);
    first = false;
  }
}

void set_header(onnx::ModelProto& m, const std::string& producer) {
  m.set_ir_version(6);
  m.set_producer_name(producer);
  m.set_producer_version("1.0.0");
  m.set_domain("org.aie");
  m.set_model_version(1);
  auto* op = m.add_opset_import();
  op->set_domain("");
  op->set_version(kOpset);
}

onnx::ModelProto build_model(const Weights& w, const ExportInfo& info) {
  check_weights(w);
  onnx::ModelProto m;
  set_header(m, info.producer);
  m.set_doc_string(info.doc);
  auto add_meta = [&](const std::string& k, const std::string& v) {
    auto* e = m.add_metadata_props();
    e->set_key(k);
    e->set_value(v);
  };
  std::string label_list;
  for (const auto& l : labels()) label_list += (label_list.empty() ? "" : ",") + l;
  add_meta("labels", label_list);
  add_meta("preprocessing", "resize to 128x128 with INTER_AREA, BGR->RGB, scale 1/255, NCHW");
  for (const auto& kv : info.metadata) add_meta(kv.first, kv.second);

  auto& g = *m.mutable_graph();
  g.set_name("aquavisnet");
  add_initializer(g, "conv1.weight", w.conv1_w);
  add_initializer(g, "conv1.bias", w.conv1_b);
  add_initializer(g, "conv2.weight", w.conv2_w);
  add_initializer(g, "conv2.bias", w.conv2_b);
  add_initializer(g, "fc1.weight", w.fc1_w);
  add_initializer(g, "fc1.bias", w.fc1_b);
  add_initializer(g, "fc2.weight", w.fc2_w);
  add_initializer(g, "fc2.bias", w.fc2_b);

  add_value_info(g.mutable_input(), "input", {1, kInputChannels, kInputSize, kInputSize}, "batch");
  add_value_info(g.mutable_output(), "probabilities", {1, kNumClasses}, "batch");

  for (int layer = 1; layer <= 2; ++layer) {
    const std::string c = "conv" + std::to_string(layer);
    auto& conv = add_node(g, "Conv", {layer == 1 ? "input" : "pool1", c + ".weight", c + ".bias"}, c);
    add_ints(conv, "kernel_shape", {3, 3});
    add_ints(conv, "strides", {1, 1});
    add_ints(conv, "pads", {0, 0, 0, 0});
    add_ints(conv, "dilations", {1, 1});
    add_int(conv, "group", 1);
    add_node(g, "Relu", {c}, "relu" + std::to_string(layer));
    add_maxpool(g, "relu" + std::to_string(layer), "pool" + std::to_string(layer), false);
  }
  add_int(add_node(g, "Flatten", {"pool2"}, "flatten"), "axis", 1);
  auto gemm = [&](const std::string& in, const std::string& name) {
    auto& n = add_node(g, "Gemm", {in, name + ".weight", name + ".bias"}, name);
    add_int(n, "transB", 1);  // weights stay [out, in] as in nn::Linear
  };
  gemm("flatten", "fc1");
  add_node(g, "Relu", {"fc1"}, "relu3");
  gemm("relu3", "fc2");
  add_int(add_node(g, "Softmax", {"fc2"}, "probabilities"), "axis", 1);
  return m;
}

WeightTensor tensor_from_proto(const onnx::TensorProto& t, const std::string& file) {
  WeightTensor out;
  size_t n = 1;
  for (auto d : t.dims()) {
    if (d <= 0) throw std::runtime_error(file + ": tensor '" + t.name() + "' has a non-positive dimension");
    out.dims.push_back(d);
    n *= static_cast<size_t>(d);
  }
  if (t.data_type() == onnx::TensorProto::FLOAT) {
    if (t.float_data_size() > 0) {
      out.values.assign(t.float_data().begin(), t.float_data().end());
    } else {
      if (t.raw_data().size() != n * sizeof(float))
        throw std::runtime_error(file + ": tensor '" + t.name() + "' has " + std::to_string(t.raw_data().size()) +
                                 " bytes of data for " + std::to_string(n) + " floats");
      out.values.resize(n);
      std::memcpy(out.values.data(), t.raw_data().data(), n * sizeof(float));
    }
  } else {
    throw std::runtime_error(file + ": tensor '" + t.name() + "' has ONNX data type " +
                             std::to_string(t.data_type()) + "; only FLOAT is read");
  }
  if (out.values.size() != n)
    throw std::runtime_error(file + ": tensor '" + t.name() + "' holds " + std::to_string(out.values.size()) +
                             " values for its shape " + dims_text(out.dims));
  return out;
}

WeightTensor transposed(const WeightTensor& t) {
  WeightTensor out;
  out.dims = {t.dims[1], t.dims[0]};
  out.values.resize(t.values.size());
  const int64_t rows = t.dims[0], cols = t.dims[1];
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t c = 0; c < cols; ++c) out.values[c * rows + r] = t.values[r * cols + c];
  return out;
}

}  // namespace

void check_weights(const Weights& w) {
  check_tensor("conv1.weight", w.conv1_w, {kConv1Filters, kInputChannels, 3, 3});
  check_tensor("conv1.bias", w.conv1_b, {kConv1Filters});
  check_tensor("conv2.weight", w.conv2_w, {kConv2Filters, kConv1Filters, 3, 3});
  check_tensor("conv2.bias", w.conv2_b, {kConv2Filters});
  check_tensor("fc1.weight", w.fc1_w, {kFc1Units, kFlattenSize});
  check_tensor("fc1.bias", w.fc1_b, {kFc1Units});
  check_tensor("fc2.weight", w.fc2_w, {kNumClasses, kFc1Units});
  check_tensor("fc2.bias", w.fc2_b, {kNumClasses});
}

Weights random_weights(uint32_t seed) {
  std::mt19937 rng(seed);
  auto fill = [&](std::vector<int64_t> dims, int64_t fan_in) {
    WeightTensor t;
    size_t n = 1;
    for (auto d : dims) n *= static_cast<size_t>(d);
    t.dims = std::move(dims);
    const float bound = 1.0f / std::sqrt(static_cast<float>(fan_in));
    std::uniform_real_distribution<float> u(-bound, bound);
    t.values.resize(n);
    for (auto& v : t.values) v = u(rng);
    return t;
  };
  Weights w;
  w.conv1_w = fill({kConv1Filters, kInputChannels, 3, 3}, kInputChannels * 9);
  w.conv1_b = fill({kConv1Filters}, kInputChannels * 9);
  w.conv2_w = fill({kConv2Filters, kConv1Filters, 3, 3}, kConv1Filters * 9);
  w.conv2_b = fill({kConv2Filters}, kConv1Filters * 9);
  w.fc1_w = fill({kFc1Units, kFlattenSize}, kFlattenSize);
  w.fc1_b = fill({kFc1Units}, kFlattenSize);
  w.fc2_w = fill({kNumClasses, kFc1Units}, kFc1Units);
  w.fc2_b = fill({kNumClasses}, kFc1Units);
  return w;
}

std::string onnx_model_bytes(const Weights& w, const ExportInfo& info) {
  std::string bytes;
  if (!build_model(w, info).SerializeToString(&bytes)) throw std::runtime_error("aquavisnet: ONNX serialisation failed");
  return bytes;
}

void write_onnx(const Weights& w, const std::string& path, const ExportInfo& info) {
  const std::string bytes = onnx_model_bytes(w, info);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("cannot open '" + path + "' for writing");
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw std::runtime_error("failed writing '" + path + "'");
}

Weights read_onnx_weights(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open ONNX model '" + path + "'");
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  onnx::ModelProto m;
  if (bytes.empty() || !m.ParseFromString(bytes) || !m.has_graph())
    throw std::runtime_error(path + ": not an ONNX model (Protobuf parse failed or no graph)");
  std::map<std::string, const onnx::TensorProto*> inits;
  for (const auto& t : m.graph().initializer()) inits[t.name()] = &t;
  auto fetch = [&](const onnx::NodeProto& n, int i) {
    if (n.input_size() <= i) throw std::runtime_error(path + ": node '" + n.name() + "' (" + n.op_type() + ") lacks input " + std::to_string(i));
    auto it = inits.find(n.input(i));
    if (it == inits.end())
      throw std::runtime_error(path + ": input '" + n.input(i) + "' of node '" + n.name() + "' is not an initializer");
    return tensor_from_proto(*it->second, path);
  };
  std::vector<std::pair<WeightTensor, WeightTensor>> convs, gemms;
  for (const auto& n : m.graph().node()) {
    if (n.op_type() == "Conv") {
      convs.emplace_back(fetch(n, 1), fetch(n, 2));
    } else if (n.op_type() == "Gemm") {
      int64_t trans_b = 0;
      for (const auto& a : n.attribute())
        if (a.name() == "transB") trans_b = a.i();
      WeightTensor b = fetch(n, 1);
      if (b.dims.size() != 2) throw std::runtime_error(path + ": Gemm '" + n.name() + "' weight is not a matrix");
      if (trans_b == 0) b = transposed(b);  // stored [in, out]; we keep [out, in]
      gemms.emplace_back(std::move(b), fetch(n, 2));
    }
  }
  if (convs.size() != 2 || gemms.size() != 2)
    throw std::runtime_error(path + ": has " + std::to_string(convs.size()) + " Conv and " + std::to_string(gemms.size()) +
                             " Gemm nodes; AquaVisNet (Table 1) has 2 and 2");
  Weights w{convs[0].first, convs[0].second, convs[1].first, convs[1].second,
            gemms[0].first, gemms[0].second, gemms[1].first, gemms[1].second};
  try {
    check_weights(w);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  return w;
}

std::string maxpool_probe_bytes(int size, bool ceil_mode) {
  onnx::ModelProto m;
  set_header(m, "aquavisnet maxpool probe");
  auto& g = *m.mutable_graph();
  g.set_name("maxpool_probe");
  add_value_info(g.mutable_input(), "input", {1, 1, size, size}, "");
  const int out = pooled_size(size, ceil_mode);
  add_value_info(g.mutable_output(), "output", {1, 1, out, out}, "");
  add_maxpool(g, "input", "output", ceil_mode);
  return m.SerializeAsString();
}

}  // namespace aie::aquavisnet
